#pragma once
// Little-endian binary records, as facecap's journals (the recorder's take journal, the studio's
// edit journal) store them: Put* append to a byte string whatever the host's byte order, a
// ByteCursor reads one payload back with every read bounds-checked (a read past the end fails
// instead of overrunning, and no count is trusted before the bytes it implies are there), and
// CRC-32C checks each record.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace facecap::io {

// CRC-32C (Castagnoli, reflected polynomial 0x82F63B78), as in iSCSI/ext4; `crc` chains calls.
std::uint32_t Crc32c(std::string_view bytes, std::uint32_t crc = 0);

void PutU32(std::string& out, std::uint32_t v);
void PutU64(std::string& out, std::uint64_t v);
void PutI64(std::string& out, std::int64_t v);
void PutF32(std::string& out, float v);  // the bits as they are (NaN payloads kept)
void PutF64(std::string& out, double v);
void PutCount(std::string& out, std::size_t n);                     // u32; FACECAP_CHECKs it fits
void PutString(std::string& out, std::string_view text);            // u32 length, the bytes
void PutFloats(std::string& out, const std::vector<float>& values);  // u32 count, the values
std::uint32_t GetU32(const char* p);

class ByteCursor {
 public:
  explicit ByteCursor(std::string_view bytes) : bytes_(bytes) {}
  bool U32(std::uint32_t& v);
  bool I32(int& v);
  bool U64(std::uint64_t& v);
  bool I64(std::int64_t& v);
  bool F32(float& v);
  bool F64(double& v);
  bool Byte(std::uint8_t& v);
  // A count of items of `item_bytes` each that must fit in what is left (bounded allocation).
  bool Count(std::uint32_t& n, std::size_t item_bytes) { return U32(n) && n <= remaining() / item_bytes; }
  bool Floats(std::vector<float>& values);  // as PutFloats wrote them
  bool String(std::string& text);           // as PutString wrote it
  bool Bytes(std::string& text, std::size_t n);
  std::size_t remaining() const { return bytes_.size() - pos_; }

 private:
  std::string_view bytes_;
  std::size_t pos_ = 0;
};

}  // namespace facecap::io
