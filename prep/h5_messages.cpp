// The object header messages of the HDF5 subset (HDF5 File Format Specification, section IV.A.2):
// dataspace, datatype, data layout and attribute. Each field is checked against the bytes of its
// message before it is used; types outside the subset are refused by name.
#include <algorithm>
#include <bit>
#include <cstring>
#include <string>

#include "prep/h5_file.h"

namespace facecap::prep::h5read {
namespace {

constexpr std::uint64_t kUndefinedAddress = ~std::uint64_t{0};
constexpr int kOffsetBytes = 8;                                      // the superblock check refuses any other size
constexpr std::uint32_t kVlenReferenceBytes = 4 + kOffsetBytes + 4;  // length, heap collection, index
constexpr int kMaxRank = 32;                                         // HDF5's own limit
constexpr std::uint64_t kMaxMembers = 256;

const char* ClassName(int type_class) {
  switch (type_class) {
    case 2: return "time";
    case 3: return "fixed-length string";
    case 4: return "bitfield";
    case 5: return "opaque";
    case 7: return "reference";
    case 8: return "enumeration";
    case 10: return "array";
    default: return "unknown";
  }
}

Datatype DecodeInteger(Cursor& in, std::uint32_t bits, std::uint32_t size) {
  const auto offset = in.Field(2, "integer bit offset");
  const auto precision = in.Field(2, "integer precision");
  if (bits & 1) in.Fail("expected a little-endian integer, found big-endian");
  if (size != 1 && size != 2 && size != 4 && size != 8)
    in.Fail("expected an integer of 1, 2, 4 or 8 bytes, found " + std::to_string(size));
  if (offset != 0 || precision != 8u * size)
    in.Fail("expected an integer using all its " + std::to_string(8 * size) + " bits, found bit offset " +
            std::to_string(offset) + " precision " + std::to_string(precision));
  Datatype type;
  type.type_class = Datatype::Class::kInteger;
  type.size = size;
  type.is_signed = (bits & 8) != 0;
  return type;
}

Datatype DecodeFloat(Cursor& in, std::uint32_t bits, std::uint32_t size) {
  const auto offset = in.Field(2, "float bit offset");
  const auto precision = in.Field(2, "float precision");
  const auto exponent_at = in.Field(1, "float exponent location");
  const auto exponent_bits = in.Field(1, "float exponent size");
  const auto mantissa_at = in.Field(1, "float mantissa location");
  const auto mantissa_bits = in.Field(1, "float mantissa size");
  const auto bias = in.Field(4, "float exponent bias");
  const auto sign_at = (bits >> 8) & 0xFF;
  const bool little_endian = (bits & 0x41) == 0;
  const bool ieee32 = size == 4 && offset == 0 && precision == 32 && exponent_at == 23 && exponent_bits == 8 &&
                      mantissa_at == 0 && mantissa_bits == 23 && bias == 127 && sign_at == 31;
  const bool ieee64 = size == 8 && offset == 0 && precision == 64 && exponent_at == 52 && exponent_bits == 11 &&
                      mantissa_at == 0 && mantissa_bits == 52 && bias == 1023 && sign_at == 63;
  // Padding bits 1–3 zero and an implied leading mantissa bit (normalisation 2), as IEEE 754.
  if (!little_endian || !(ieee32 || ieee64) || (bits & 0x0E) != 0 || ((bits >> 4) & 3) != 2)
    in.Fail("expected a little-endian IEEE 754 float32 or float64");
  Datatype type;
  type.type_class = Datatype::Class::kFloat;
  type.size = size;
  return type;
}

Datatype DecodeCompound(Cursor& in, int version, std::uint32_t bits, std::uint32_t size, int depth) {
  const std::uint64_t members = bits & 0xFFFF;
  if (members == 0 || members > kMaxMembers)
    in.Fail("expected a compound of 1 to " + std::to_string(kMaxMembers) + " members, found " +
            std::to_string(members));
  // Version 3 stores member offsets in as few bytes as the compound size needs.
  const int offset_bytes =
      version >= 3 ? static_cast<int>(std::bit_width(std::max<std::uint32_t>(size, 1)) - 1) / 8 + 1 : 4;
  Datatype type;
  type.type_class = Datatype::Class::kCompound;
  type.size = size;
  for (std::uint64_t m = 0; m < members; ++m) {
    const std::size_t start = in.used();
    const void* nul = std::memchr(in.here(), 0, in.remaining());
    if (!nul) in.Fail("unterminated compound member name");
    const auto length = static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - in.here());
    const std::uint8_t* name = in.Take(length + 1, "compound member name");
    Datatype::Member member;
    member.name.assign(reinterpret_cast<const char*>(name), length);
    if (version < 3) {
      while ((in.used() - start) % 8 != 0) in.Skip(1, "compound member name padding");
    }
    member.offset = static_cast<std::uint32_t>(in.Field(offset_bytes, "compound member offset"));
    if (version == 1) {
      const auto dimensions = in.Field(1, "compound member dimensionality");
      if (dimensions != 0) in.Fail("compound member \"" + member.name + "\" is an array (not in the corpus format)");
      in.Skip(3 + 4 + 4 + 16, "compound member array description");
    }
    member.type = DecodeDatatype(in, depth + 1);
    if (static_cast<std::uint64_t>(member.offset) + member.type.size > size)
      in.Fail("compound member \"" + member.name + "\" (bytes " + std::to_string(member.offset) + "+" +
              std::to_string(member.type.size) + ") lies outside the compound's " + std::to_string(size) + " bytes");
    if (type.FindMember(member.name)) in.Fail("compound member \"" + member.name + "\" appears twice");
    type.members.push_back(std::move(member));
  }
  return type;
}

}  // namespace

std::uint64_t Cursor::Field(int bytes, const char* what) {
  return LoadLe(Take(static_cast<std::size_t>(bytes), what), bytes);
}

const std::uint8_t* Cursor::Take(std::size_t n, const char* what) {
  if (n > remaining())
    Fail(std::string("truncated ") + what + " (" + std::to_string(n) + " bytes needed, " + std::to_string(remaining()) +
         " left in the message)");
  const std::uint8_t* p = data_ + pos_;
  pos_ += n;
  return p;
}

void Cursor::Align8(const char* what) {
  const std::size_t padded = (pos_ + 7) / 8 * 8;
  Skip(padded - pos_, what);
}

std::uint64_t LoadLe(const std::uint8_t* p, int bytes) {
  std::uint64_t value = 0;
  for (int i = bytes - 1; i >= 0; --i) value = (value << 8) | p[i];
  return value;
}

double NumberAt(const Datatype& type, const std::uint8_t* p) {
  const std::uint64_t raw = LoadLe(p, static_cast<int>(type.size));
  if (type.type_class == Datatype::Class::kFloat)
    return type.size == 4 ? static_cast<double>(std::bit_cast<float>(static_cast<std::uint32_t>(raw)))
                          : std::bit_cast<double>(raw);
  if (!type.is_signed) return static_cast<double>(raw);
  const int shift = 64 - 8 * static_cast<int>(type.size);  // sign-extend the stored width
  return static_cast<double>(static_cast<std::int64_t>(raw << shift) >> shift);
}

std::uint64_t Dataspace::count() const {
  if (null) return 0;
  std::uint64_t n = 1;
  for (auto d : dims) n *= d;
  return n;
}

const Datatype::Member* Datatype::FindMember(const std::string& name) const {
  for (const auto& m : members)
    if (m.name == name) return &m;
  return nullptr;
}

std::string Datatype::Describe() const {
  switch (type_class) {
    case Class::kInteger: return (is_signed ? "int" : "uint") + std::to_string(8 * size);
    case Class::kFloat: return "float" + std::to_string(8 * size);
    case Class::kVlenString: return "variable-length string";
    case Class::kCompound: return "compound";
  }
  return "?";
}

Dataspace DecodeDataspace(Cursor& in) {
  const auto version = in.Field(1, "dataspace version");
  const auto rank = in.Field(1, "dataspace rank");
  const auto flags = in.Field(1, "dataspace flags");
  Dataspace space;
  if (version == 1) {
    in.Skip(5, "dataspace reserved bytes");
  } else if (version == 2) {
    const auto kind = in.Field(1, "dataspace type");
    if (kind > 2) in.Fail("unknown dataspace type " + std::to_string(kind));
    space.null = kind == 2;
    if (kind != 1 && rank != 0) in.Fail("a scalar or null dataspace with rank " + std::to_string(rank));
  } else {
    in.Fail("unknown dataspace version " + std::to_string(version));
  }
  if (rank > kMaxRank) in.Fail("dataspace rank " + std::to_string(rank) + " (HDF5 allows at most 32)");
  if (flags & 2) in.Fail("dataspace with a permutation (never written by HDF5)");
  std::uint64_t count = 1;
  for (std::uint64_t d = 0; d < rank; ++d) {
    const auto dim = in.Field(8, "dataspace dimension");
    // Element counts stay below 2^62 so that count × element size cannot overflow unnoticed.
    if (dim != 0 && count > (std::uint64_t{1} << 62) / dim) in.Fail("dataspace of more than 2^62 elements");
    count *= dim;
    space.dims.push_back(dim);
  }
  if (flags & 1) in.Skip(8 * rank, "dataspace maximum dimensions");
  return space;
}

Datatype DecodeDatatype(Cursor& in, int depth) {
  if (depth > 4) in.Fail("datatype nested more than 4 levels deep");
  const auto head = in.Field(1, "datatype class and version");
  const auto bits = static_cast<std::uint32_t>(in.Field(3, "datatype class bits"));
  const auto size = static_cast<std::uint32_t>(in.Field(4, "datatype size"));
  const int type_class = static_cast<int>(head & 0x0F);
  const int version = static_cast<int>(head >> 4);
  if (version < 1 || version > 3) in.Fail("unknown datatype version " + std::to_string(version));
  switch (type_class) {
    case 0: return DecodeInteger(in, bits, size);
    case 1: return DecodeFloat(in, bits, size);
    case 6: return DecodeCompound(in, version, bits, size, depth);
    case 9: {
      if ((bits & 0x0F) != 1)
        in.Fail("variable-length sequence (only variable-length strings are in the corpus format)");
      const Datatype base = DecodeDatatype(in, depth + 1);
      if (base.type_class != Datatype::Class::kInteger || base.size != 1)
        in.Fail("variable-length string of " + base.Describe() + " characters (expected 1-byte characters)");
      if (size != kVlenReferenceBytes)
        in.Fail("variable-length string reference of " + std::to_string(size) + " bytes (expected " +
                std::to_string(kVlenReferenceBytes) + ")");
      Datatype type;
      type.type_class = Datatype::Class::kVlenString;
      type.size = size;
      return type;
    }
    default:
      in.Fail(std::string("datatype class ") + std::to_string(type_class) + " (" + ClassName(type_class) +
              ") is not in the corpus format");
  }
}

Storage DecodeLayout(Cursor& in) {
  const auto version = in.Field(1, "layout version");
  if (version != 3 && version != 4)
    in.Fail("data layout message version " + std::to_string(version) + " (expected 3 or 4, HDF5 1.6 and later)");
  const auto layout = in.Field(1, "layout class");
  Storage storage;
  if (layout == 0) {
    storage.size = in.Field(2, "compact data size");
    storage.address = in.offset();
    in.Skip(static_cast<std::size_t>(storage.size), "compact data");
  } else if (layout == 1) {
    const auto address = in.Field(8, "contiguous data address");
    storage.size = in.Field(8, "contiguous data size");
    if (address != kUndefinedAddress) storage.address = address;
  } else if (layout == 2) {
    in.Fail(
        "chunked storage (compressed or extendible datasets) is not in the corpus format; export it again "
        "with facecap prep");
  } else {
    in.Fail("data layout class " + std::to_string(layout) + " (virtual or unknown) is not in the corpus format");
  }
  return storage;
}

Attribute DecodeAttribute(Cursor& in) {
  const auto version = in.Field(1, "attribute version");
  if (version < 1 || version > 3) in.Fail("unknown attribute message version " + std::to_string(version));
  const auto flags = in.Field(1, "attribute flags");
  if (version >= 2 && (flags & 3)) in.Fail("attribute with a shared datatype or dataspace");
  const auto name_size = in.Field(2, "attribute name size");
  const auto type_size = in.Field(2, "attribute datatype size");
  const auto space_size = in.Field(2, "attribute dataspace size");
  if (version == 3) in.Skip(1, "attribute name encoding");
  // Version 1 pads the name, datatype and dataspace to multiples of 8 bytes.
  auto padded = [&](std::uint64_t n) { return version == 1 ? (n + 7) / 8 * 8 : n; };
  Attribute attribute;
  const std::uint8_t* name = in.Take(static_cast<std::size_t>(padded(name_size)), "attribute name");
  if (name_size == 0 || name[name_size - 1] != 0) in.Fail("attribute name without its terminating NUL");
  attribute.name.assign(reinterpret_cast<const char*>(name), std::strlen(reinterpret_cast<const char*>(name)));
  // The datatype and dataspace are reported as the attribute's.
  const std::string object = in.object() + " attribute \"" + attribute.name + "\"";
  {
    const std::uint64_t at = in.offset();
    const std::uint8_t* bytes = in.Take(static_cast<std::size_t>(padded(type_size)), "attribute datatype");
    Cursor type(in.file(), bytes, static_cast<std::size_t>(type_size), at, object);
    attribute.type = DecodeDatatype(type);
  }
  {
    const std::uint64_t at = in.offset();
    const std::uint8_t* bytes = in.Take(static_cast<std::size_t>(padded(space_size)), "attribute dataspace");
    Cursor space(in.file(), bytes, static_cast<std::size_t>(space_size), at, object);
    attribute.space = DecodeDataspace(space);
  }
  const std::uint64_t count = attribute.space.count();
  if (count > in.remaining() / std::max<std::uint32_t>(attribute.type.size, 1))
    in.Fail("attribute \"" + attribute.name + "\" declares " + std::to_string(count) + " values of " +
            std::to_string(attribute.type.size) + " bytes, its message holds " + std::to_string(in.remaining()));
  attribute.data_offset = in.offset();
  attribute.data_size = count * attribute.type.size;
  in.Skip(static_cast<std::size_t>(attribute.data_size), "attribute values");
  return attribute;
}

}  // namespace facecap::prep::h5read
