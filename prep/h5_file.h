#pragma once
// A bounded, validating reader of the HDF5 subset that facecap's corpus writer produces
// (docs/corpus-format.md, "Reading it back"): superblock version 0/1 with 8-byte offsets, version-1 object
// headers, symbol-table groups (v1 B-trees, symbol nodes, local heaps), attributes, contiguous or
// compact datasets of little-endian integers, IEEE floats, variable-length strings (global heap)
// and compounds of those. Anything outside it (chunked or filtered data, the newer group and
// header formats, shared messages, external files) is refused with a FormatError naming it.
//
// Why not libhdf5: libhdf5 1.10 trusts the file. A damaged attribute message, global heap or
// variable-length string reference makes it read out of bounds or allocate gigabytes (seen with a
// single flipped byte), and its API exposes neither the raw heap references nor the messages, so
// nothing can be checked before calling it. Here every offset, length and count is checked
// against the bytes that hold it before use, so a damaged or hostile file ends in a FormatError,
// and what is allocated is bounded by the file's real size. Writing still uses libhdf5.
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/error.h"

namespace facecap::prep::h5read {

// The bytes of an HDF5 file: a file read on demand, or a buffer in memory (not owned).
class FileBytes {
 public:
  // Throws IoError when the file cannot be opened.
  static std::unique_ptr<FileBytes> Open(const std::string& path);
  static std::unique_ptr<FileBytes> Memory(const void* data, std::uint64_t size);
  virtual ~FileBytes() = default;
  virtual std::uint64_t size() const = 0;
  // Copies [offset, offset + n) to `out`; requires offset + n <= size(). Throws IoError when the
  // file cannot be read.
  virtual void Copy(std::uint64_t offset, void* out, std::size_t n) const = 0;
};

struct Datatype {
  enum class Class { kInteger, kFloat, kVlenString, kCompound };
  struct Member;
  Class type_class = Class::kInteger;
  std::uint32_t size = 0;       // bytes per element in the file
  bool is_signed = false;       // kInteger
  std::vector<Member> members;  // kCompound
  const Member* FindMember(const std::string& name) const;
  bool numeric() const { return type_class == Class::kInteger || type_class == Class::kFloat; }
  std::string Describe() const;  // e.g. "float32", "uint8", "variable-length string", "compound"
};
struct Datatype::Member {
  std::string name;
  std::uint32_t offset = 0;
  Datatype type;
};

struct Dataspace {
  bool null = false;                // no elements at all
  std::vector<std::uint64_t> dims;  // empty = scalar (one element)
  std::uint64_t count() const;      // elements (checked not to overflow when decoded)
};

struct Attribute {
  std::string name;
  Datatype type;
  Dataspace space;
  std::uint64_t data_offset = 0;  // file offset of the values (inside the object header)
  std::uint64_t data_size = 0;
};

// Where a dataset's values are: inside its object header (compact) or in one contiguous run.
// `address` is nullopt when the dataset has no storage allocated (it would read as fill values).
struct Storage {
  std::optional<std::uint64_t> address;
  std::uint64_t size = 0;
};

struct Object {
  std::string path;  // "/utterances/s001-happy-1"
  std::uint64_t address = 0;
  std::vector<Attribute> attributes;
  // A group (symbol table) or a dataset (type, space and storage); neither for other objects.
  std::optional<std::uint64_t> btree, local_heap;
  std::optional<Datatype> type;
  std::optional<Dataspace> space;
  std::optional<Storage> storage;
  bool is_group() const { return btree.has_value(); }
  bool is_dataset() const { return type && space && storage; }
  const Attribute* FindAttribute(const std::string& name) const;
};

// Limits on what one file may declare, each far above what a facecap corpus needs; a file that
// exceeds one is refused (with the limit in the message) before anything is allocated for it.
struct Limits {
  int max_tree_depth = 16;                    // B-tree levels and datatype nesting
  std::uint64_t max_objects = 1u << 20;       // object headers visited
  std::uint64_t max_chunk_bytes = 1u << 24;   // one object header chunk or local heap
  std::uint64_t max_string_bytes = 1u << 20;  // one variable-length string
  // Everything read (structures and values) stays below read_multiple × the file's size +
  // read_allowance, so objects linked many times cannot multiply what a small file makes the
  // reader allocate. A corpus reads each byte about once.
  std::uint64_t read_multiple = 4;
  std::uint64_t read_allowance = std::uint64_t{16} << 20;
};

// One opened HDF5 file. Every throw is FormatError(name, byte offset, "<object>: <what>").
class File {
 public:
  // Reads and checks the superblock: signature at byte 0, version 0 or 1, 8-byte offsets and
  // lengths, no driver info, an end-of-file address within the real file size.
  File(std::unique_ptr<FileBytes> bytes, std::string name, Limits limits = {});
  ~File();
  File(const File&) = delete;
  File& operator=(const File&) = delete;

  const std::string& name() const { return name_; }
  std::uint64_t size() const { return bytes_->size(); }
  Object Root();
  // Link names of a group (sorted) with the object header address of each.
  std::map<std::string, std::uint64_t> Links(const Object& group);
  // The object header at `address` (a value of Links), decoded; `path` names it in errors.
  Object Open(std::uint64_t address, const std::string& path);
  // The object linked as `name` in `group`, decoded; nullopt when there is no such link.
  std::optional<Object> Child(const Object& group, const std::string& name);

  // Values of an attribute or dataset as doubles / 64-bit integers (any supported numeric type;
  // integers that do not fit an int64 are refused).
  std::vector<double> Doubles(const Object& owner, const Attribute& attribute);
  std::vector<std::string> Strings(const Object& owner, const Attribute& attribute);
  // A dataset's bytes (element size × count), checked: storage allocated, of exactly that size,
  // inside the file.
  std::vector<std::uint8_t> RawData(const Object& dataset);
  // One variable-length string from its 16-byte on-disk reference (length, heap collection,
  // index); `where` names the object for errors.
  std::string VlenString(const std::uint8_t* reference, std::uint64_t reference_offset, const std::string& where);

  [[noreturn]] void Fail(std::uint64_t offset, const std::string& object, const std::string& what) const;

 private:
  struct Collection;  // a parsed global heap collection: index → (offset, size)
  std::vector<std::uint8_t> Read(std::uint64_t offset, std::uint64_t n, const std::string& object, const char* what);
  const Collection& HeapCollection(std::uint64_t address, const std::string& where);
  void WalkBtree(std::uint64_t address, int level, const std::vector<std::uint8_t>& heap, const std::string& path,
                 std::map<std::string, std::uint64_t>& links, int depth);

  std::unique_ptr<FileBytes> bytes_;
  std::string name_;
  Limits limits_;
  std::uint64_t end_ = 0;  // the superblock's end-of-file address
  int leaf_k_ = 0, internal_k_ = 0;
  std::uint64_t root_ = 0;
  std::uint64_t objects_decoded_ = 0;
  std::uint64_t budget_ = 0;  // bytes that may still be read (Limits::read_multiple)
  std::map<std::uint64_t, std::unique_ptr<Collection>> collections_;
  std::map<std::uint64_t, std::uint64_t> collection_extents_;  // start → end of each parsed collection
};

// Reads little-endian fields from the bytes of one message or block (file offset `offset`),
// failing through `file.Fail` instead of reading past them.
class Cursor {
 public:
  Cursor(const File& file, const std::uint8_t* data, std::size_t n, std::uint64_t offset, const std::string& object)
      : file_(file), data_(data), n_(n), offset_(offset), object_(object) {}
  std::uint64_t Field(int bytes, const char* what);  // 1 ≤ bytes ≤ 8
  const std::uint8_t* Take(std::size_t n, const char* what);
  void Skip(std::size_t n, const char* what) { Take(n, what); }
  // Skips to the next multiple of 8 bytes from the start (version-1 messages pad their parts).
  void Align8(const char* what);
  const std::uint8_t* here() const { return data_ + pos_; }
  std::size_t used() const { return pos_; }
  std::size_t remaining() const { return n_ - pos_; }
  std::uint64_t offset() const { return offset_ + pos_; }
  const std::string& object() const { return object_; }
  const File& file() const { return file_; }
  [[noreturn]] void Fail(const std::string& what) const { file_.Fail(offset(), object_, what); }

 private:
  const File& file_;
  const std::uint8_t* data_;
  std::size_t n_;
  std::size_t pos_ = 0;
  std::uint64_t offset_;
  const std::string& object_;
};

// Decoders of single header messages (h5_messages.cpp), each consuming its part of the cursor.
Dataspace DecodeDataspace(Cursor& in);
Datatype DecodeDatatype(Cursor& in, int depth = 0);
Storage DecodeLayout(Cursor& in);
Attribute DecodeAttribute(Cursor& in);

// Little-endian value of `bytes` bytes at p (1 ≤ bytes ≤ 8).
std::uint64_t LoadLe(const std::uint8_t* p, int bytes);
// One element of a numeric type at p as a double (integers above 2^53 lose precision).
double NumberAt(const Datatype& type, const std::uint8_t* p);

}  // namespace facecap::prep::h5read
