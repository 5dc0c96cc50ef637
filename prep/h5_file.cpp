// The file-level structures of the HDF5 subset (HDF5 File Format Specification, sections II–IV):
// superblock, version-1 object headers with their continuation chunks, symbol-table groups
// (v1 B-tree nodes, symbol table nodes, local heaps) and global heap collections. Every address is
// checked against the superblock's end of file (itself checked against the real size) before it
// is read, every count against the bytes that hold it, and every walk is bounded (depth, visits).
#include "prep/h5_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iterator>
#include <set>

namespace facecap::prep::h5read {
namespace {

constexpr std::uint64_t kUndefinedAddress = ~std::uint64_t{0};
constexpr std::uint8_t kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1A, '\n'};
constexpr std::size_t kMaxMessages = 65535;  // a version-1 header counts them in 16 bits
constexpr std::size_t kMaxChunks = 1024;
constexpr std::size_t kSymbolEntryBytes = 40;  // name offset, header address, cache type, reserved, scratch

class DescriptorBytes final : public FileBytes {
 public:
  DescriptorBytes(int fd, std::uint64_t size, std::string path) : fd_(fd), size_(size), path_(std::move(path)) {}
  ~DescriptorBytes() override { ::close(fd_); }
  std::uint64_t size() const override { return size_; }
  void Copy(std::uint64_t offset, void* out, std::size_t n) const override {
    auto* p = static_cast<char*>(out);
    while (n > 0) {
      const ssize_t got = ::pread(fd_, p, n, static_cast<off_t>(offset));
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0)
        throw IoError("cannot read " + path_ + " at byte " + std::to_string(offset) + ": " +
                      (got < 0 ? std::strerror(errno) : "the file became shorter while it was read"));
      p += got;
      offset += static_cast<std::uint64_t>(got);
      n -= static_cast<std::size_t>(got);
    }
  }

 private:
  int fd_;
  std::uint64_t size_;
  std::string path_;
};

class MemoryBytes final : public FileBytes {
 public:
  MemoryBytes(const void* data, std::uint64_t size) : data_(static_cast<const std::uint8_t*>(data)), size_(size) {}
  std::uint64_t size() const override { return size_; }
  void Copy(std::uint64_t offset, void* out, std::size_t n) const override {
    if (n > 0) std::memcpy(out, data_ + offset, n);
  }

 private:
  const std::uint8_t* data_;
  std::uint64_t size_;
};

std::string Hex(std::uint64_t value) {
  char buffer[24];
  std::snprintf(buffer, sizeof buffer, "0x%llx", static_cast<unsigned long long>(value));
  return buffer;
}

}  // namespace

std::unique_ptr<FileBytes> FileBytes::Open(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw IoError("cannot open " + path + ": " + std::strerror(errno));
  struct stat info {};
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    throw IoError("cannot open " + path + ": not a regular file");
  }
  return std::make_unique<DescriptorBytes>(fd, static_cast<std::uint64_t>(info.st_size), path);
}

std::unique_ptr<FileBytes> FileBytes::Memory(const void* data, std::uint64_t size) {
  return std::make_unique<MemoryBytes>(data, size);
}

const Attribute* Object::FindAttribute(const std::string& name) const {
  for (const auto& a : attributes)
    if (a.name == name) return &a;
  return nullptr;
}

// A parsed global heap collection: where each object's bytes are.
struct File::Collection {
  struct Entry {
    std::uint64_t offset;
    std::uint64_t size;
  };
  std::map<std::uint64_t, Entry> objects;  // heap object index → bytes in the file
};

File::~File() = default;

void File::Fail(std::uint64_t offset, const std::string& object, const std::string& what) const {
  throw FormatError::AtByte(name_, offset, (object.empty() ? std::string() : object + ": ") + what);
}

File::File(std::unique_ptr<FileBytes> bytes, std::string name, Limits limits)
    : bytes_(std::move(bytes)), name_(std::move(name)), limits_(limits) {
  const std::uint64_t size = bytes_->size();
  std::uint8_t head[128] = {};
  bytes_->Copy(0, head, static_cast<std::size_t>(std::min<std::uint64_t>(size, sizeof head)));
  if (size < 8 || std::memcmp(head, kSignature, 8) != 0)
    Fail(0, "",
         "expected an HDF5 file (signature \\211HDF\\r\\n\\032\\n at byte 0; a facecap corpus.h5, "
         "docs/corpus-format.md)");
  const int version = head[8];
  if (version >= 2)
    Fail(8, "superblock",
         "version " + std::to_string(version) +
             " (HDF5's newest file format) is not the corpus format; export it again with facecap prep");
  const std::size_t fixed = version == 0 ? 24 : 28;  // version 1 adds the indexed-storage K
  if (size < fixed + 32 + kSymbolEntryBytes)
    Fail(size, "superblock", "truncated (the file has " + std::to_string(size) + " bytes)");
  if (head[13] != 8 || head[14] != 8)
    Fail(13, "superblock",
         "expected 8-byte offsets and lengths, found " + std::to_string(head[13]) + " and " + std::to_string(head[14]));
  leaf_k_ = static_cast<int>(LoadLe(head + 16, 2));
  internal_k_ = static_cast<int>(LoadLe(head + 18, 2));
  if (leaf_k_ < 1 || leaf_k_ > 1024 || internal_k_ < 1 || internal_k_ > 1024)
    Fail(16, "superblock",
         "group B-tree K values " + std::to_string(leaf_k_) + " and " + std::to_string(internal_k_) +
             " (expected 1–1024)");
  const std::uint8_t* p = head + fixed;
  const std::uint64_t base = LoadLe(p, 8), end = LoadLe(p + 16, 8), driver = LoadLe(p + 24, 8);
  if (base != 0) Fail(fixed, "superblock", "base address " + std::to_string(base) + " (expected 0: no user block)");
  if (driver != kUndefinedAddress) Fail(fixed + 24, "superblock", "a driver information block (family or multi files)");
  if (end > size)
    Fail(fixed + 16, "superblock",
         "end of file at byte " + std::to_string(end) + " but the file has " + std::to_string(size) +
             " bytes (truncated?)");
  if (end < fixed + 32 + kSymbolEntryBytes)
    Fail(fixed + 16, "superblock", "end of file " + std::to_string(end) + " inside the superblock");
  end_ = end;
  budget_ = limits_.read_allowance + std::min<std::uint64_t>(size, std::uint64_t{1} << 56) * limits_.read_multiple;
  root_ = LoadLe(p + 32 + 8, 8);  // the root symbol table entry: name offset, then header address
  if (root_ >= end_)
    Fail(fixed + 40, "superblock", "root group header at byte " + std::to_string(root_) + ", past the end");
}

std::vector<std::uint8_t> File::Read(std::uint64_t offset, std::uint64_t n, const std::string& object,
                                     const char* what) {
  if (offset > end_ || n > end_ - offset)
    Fail(offset, object,
         std::string(what) + " of " + std::to_string(n) + " bytes at byte " + std::to_string(offset) +
             " lies past the end of the file (" + std::to_string(end_) + " bytes)");
  if (n > budget_)
    Fail(offset, object,
         "reading it would take the bytes read past " + std::to_string(limits_.read_multiple) +
             " × the file's size + " + std::to_string(limits_.read_allowance >> 20) +
             " MiB: objects are shared or nested in ways no corpus writer produces");
  budget_ -= n;
  std::vector<std::uint8_t> out(static_cast<std::size_t>(n));
  bytes_->Copy(offset, out.data(), out.size());
  return out;
}

Object File::Root() { return Open(root_, "/"); }

Object File::Open(std::uint64_t address, const std::string& path) {
  if (++objects_decoded_ > limits_.max_objects)
    Fail(address, path, "more than " + std::to_string(limits_.max_objects) + " objects");
  const auto prefix = Read(address, 16, path, "object header");
  if (std::memcmp(prefix.data(), "OHDR", 4) == 0)
    Fail(address, path, "version 2 object header (HDF5's newest file format) is not the corpus format");
  if (prefix[0] != 1)
    Fail(address, path, "expected a version 1 object header, found version " + std::to_string(prefix[0]));
  Object object;
  object.path = path;
  object.address = address;
  struct Chunk {
    std::uint64_t offset, size;
  };
  std::vector<Chunk> chunks{{address + 16, LoadLe(prefix.data() + 8, 4)}};
  std::set<std::uint64_t> chunk_starts{address + 16};
  std::size_t messages = 0;
  for (std::size_t c = 0; c < chunks.size(); ++c) {
    const Chunk chunk = chunks[c];
    if (chunk.size > limits_.max_chunk_bytes)
      Fail(chunk.offset, path,
           "object header chunk of " + std::to_string(chunk.size) + " bytes (at most " +
               std::to_string(limits_.max_chunk_bytes) + ")");
    const auto bytes = Read(chunk.offset, chunk.size, path, "object header chunk");
    std::size_t at = 0;
    while (at < bytes.size()) {
      const std::uint64_t message_offset = chunk.offset + at;
      if (bytes.size() - at < 8) Fail(message_offset, path, "truncated header message");
      if (++messages > kMaxMessages) Fail(message_offset, path, "more than 65535 header messages");
      const auto type = LoadLe(&bytes[at], 2);
      const auto size = LoadLe(&bytes[at + 2], 2);
      const auto flags = bytes[at + 4];
      at += 8;
      if (size > bytes.size() - at)
        Fail(message_offset, path, "header message of " + std::to_string(size) + " bytes overruns its chunk");
      Cursor in(*this, &bytes[at], static_cast<std::size_t>(size), chunk.offset + at, path);
      at += static_cast<std::size_t>(size);
      if (flags & 2) in.Fail("shared header message (type " + std::to_string(type) + ") is not in the corpus format");
      // Only "constant" and "do not share" are set on the messages of a file libhdf5 wrote; the
      // other bits are for unknown or shared messages.
      if (flags & ~0x05) in.Fail("header message flags " + Hex(flags) + " (expected only 0x1 and 0x4)");
      switch (type) {
        case 0x00:
        case 0x04:
        case 0x05:
        case 0x0D:
        case 0x0E:
        case 0x12:
        case 0x16: break;  // nil, fill values (unallocated data is refused instead), comment, times, reference count
        case 0x01:
          if (object.space) in.Fail("two dataspace messages");
          object.space = DecodeDataspace(in);
          break;
        case 0x03:
          if (object.type) in.Fail("two datatype messages");
          object.type = DecodeDatatype(in);
          break;
        case 0x08:
          if (object.storage) in.Fail("two data layout messages");
          object.storage = DecodeLayout(in);
          break;
        case 0x0C: {
          Attribute attribute = DecodeAttribute(in);
          if (object.FindAttribute(attribute.name)) in.Fail("attribute \"" + attribute.name + "\" appears twice");
          object.attributes.push_back(std::move(attribute));
          break;
        }
        case 0x10: {
          const Chunk next{in.Field(8, "continuation address"), in.Field(8, "continuation length")};
          if (chunks.size() >= kMaxChunks) in.Fail("more than 1024 header continuation chunks");
          if (!chunk_starts.insert(next.offset).second)
            in.Fail("header continuation loops back to byte " + std::to_string(next.offset));
          chunks.push_back(next);
          break;
        }
        case 0x11:
          if (object.btree) in.Fail("two symbol table messages");
          object.btree = in.Field(8, "symbol table B-tree address");
          object.local_heap = in.Field(8, "symbol table local heap address");
          break;
        case 0x02:
        case 0x06:
        case 0x0A:
        case 0x15:
          in.Fail(
              "the newer group or attribute storage (link and attribute info, HDF5 1.8 format) is not in the "
              "corpus format");
        case 0x07: in.Fail("external data files are not in the corpus format");
        case 0x0B: in.Fail("filtered (compressed) data is not in the corpus format");
        default: in.Fail("header message type " + Hex(type) + " is not in the corpus format");
      }
    }
  }
  const bool any = object.type || object.space || object.storage;
  if (any && !object.is_dataset()) Fail(address, path, "a dataset header without its datatype, dataspace and layout");
  if (object.is_group() && any) Fail(address, path, "both a group and a dataset");
  return object;
}

std::map<std::string, std::uint64_t> File::Links(const Object& group) {
  if (!group.is_group()) Fail(group.address, group.path, "expected a group");
  const std::string& path = group.path;
  const auto header = Read(*group.local_heap, 32, path, "local heap");
  if (std::memcmp(header.data(), "HEAP", 4) != 0 || header[4] != 0)
    Fail(*group.local_heap, path, "expected a version 0 local heap (signature HEAP)");
  const std::uint64_t heap_size = LoadLe(&header[8], 8), heap_data = LoadLe(&header[24], 8);
  if (heap_size > limits_.max_chunk_bytes)
    Fail(*group.local_heap, path,
         "local heap of " + std::to_string(heap_size) + " bytes (at most " + std::to_string(limits_.max_chunk_bytes) +
             ")");
  const auto heap = Read(heap_data, heap_size, path, "local heap data");
  std::map<std::string, std::uint64_t> links;
  WalkBtree(*group.btree, -1, heap, path, links, 0);
  return links;
}

void File::WalkBtree(std::uint64_t address, int level, const std::vector<std::uint8_t>& heap, const std::string& path,
                     std::map<std::string, std::uint64_t>& links, int depth) {
  if (depth > limits_.max_tree_depth)
    Fail(address, path, "group B-tree deeper than " + std::to_string(limits_.max_tree_depth) + " levels");
  if (++objects_decoded_ > limits_.max_objects)
    Fail(address, path, "more than " + std::to_string(limits_.max_objects) + " objects");
  const auto head = Read(address, 24, path, "group B-tree node");
  if (std::memcmp(head.data(), "TREE", 4) != 0 || head[4] != 0)
    Fail(address, path, "expected a group B-tree node (signature TREE, type 0)");
  const int node_level = head[5];
  const auto used = LoadLe(&head[6], 2);
  if (level >= 0 && node_level != level)
    Fail(address, path,
         "B-tree node of level " + std::to_string(node_level) + " where level " + std::to_string(level) +
             " was expected");
  if (used > 2u * static_cast<unsigned>(internal_k_))
    Fail(address, path,
         "B-tree node with " + std::to_string(used) + " entries (at most " + std::to_string(2 * internal_k_) + ")");
  // Keys (local heap offsets) and children alternate, starting and ending with a key.
  const auto body = Read(address + 24, used * 16 + 8, path, "group B-tree node");
  for (std::uint64_t i = 0; i < used; ++i) {
    const std::uint64_t child = LoadLe(&body[16 * i + 8], 8);
    if (node_level > 0) {
      WalkBtree(child, node_level - 1, heap, path, links, depth + 1);
      continue;
    }
    if (++objects_decoded_ > limits_.max_objects)
      Fail(child, path, "more than " + std::to_string(limits_.max_objects) + " objects");
    const auto node = Read(child, 8, path, "symbol table node");
    if (std::memcmp(node.data(), "SNOD", 4) != 0 || node[4] != 1)
      Fail(child, path, "expected a version 1 symbol table node (signature SNOD)");
    const auto symbols = LoadLe(&node[6], 2);
    if (symbols > 2u * static_cast<unsigned>(leaf_k_))
      Fail(child, path,
           "symbol table node with " + std::to_string(symbols) + " entries (at most " + std::to_string(2 * leaf_k_) +
               ")");
    const auto entries = Read(child + 8, symbols * kSymbolEntryBytes, path, "symbol table entries");
    for (std::uint64_t s = 0; s < symbols; ++s) {
      const std::uint8_t* entry = &entries[s * kSymbolEntryBytes];
      const std::uint64_t entry_offset = child + 8 + s * kSymbolEntryBytes;
      const std::uint64_t name_at = LoadLe(entry, 8), target = LoadLe(entry + 8, 8);
      if (name_at >= heap.size()) Fail(entry_offset, path, "link name outside the group's local heap");
      const void* nul = std::memchr(&heap[name_at], 0, heap.size() - name_at);
      if (!nul || nul == &heap[name_at]) Fail(entry_offset, path, "empty or unterminated link name");
      std::string name(reinterpret_cast<const char*>(&heap[name_at]),
                       static_cast<const std::uint8_t*>(nul) - &heap[name_at]);
      if (target >= end_) Fail(entry_offset, path, "link \"" + name + "\" points past the end of the file");
      if (!links.emplace(name, target).second) Fail(entry_offset, path, "link \"" + name + "\" appears twice");
    }
  }
}

std::optional<Object> File::Child(const Object& group, const std::string& name) {
  const auto links = Links(group);
  const auto it = links.find(name);
  if (it == links.end()) return std::nullopt;
  return Open(it->second, (group.path == "/" ? "/" : group.path + "/") + name);
}

std::vector<double> File::Doubles(const Object& owner, const Attribute& attribute) {
  const std::string where = owner.path + " attribute \"" + attribute.name + "\"";
  if (!attribute.type.numeric())
    Fail(attribute.data_offset, where, "expected numbers, found " + attribute.type.Describe());
  const auto bytes = Read(attribute.data_offset, attribute.data_size, where, "attribute values");
  std::vector<double> out;
  for (std::size_t at = 0; at < bytes.size(); at += attribute.type.size)
    out.push_back(NumberAt(attribute.type, &bytes[at]));
  return out;
}

std::vector<std::string> File::Strings(const Object& owner, const Attribute& attribute) {
  const std::string where = owner.path + " attribute \"" + attribute.name + "\"";
  if (attribute.type.type_class != Datatype::Class::kVlenString)
    Fail(attribute.data_offset, where, "expected variable-length strings, found " + attribute.type.Describe());
  const auto bytes = Read(attribute.data_offset, attribute.data_size, where, "attribute values");
  std::vector<std::string> out;
  for (std::size_t at = 0; at < bytes.size(); at += attribute.type.size)
    out.push_back(VlenString(&bytes[at], attribute.data_offset + at, where));
  return out;
}

std::vector<std::uint8_t> File::RawData(const Object& dataset) {
  const std::uint64_t count = dataset.space->count();
  const std::uint64_t expected = count * dataset.type->size;  // < 2^62 · 2^32: checked below
  if (dataset.type->size != 0 && expected / dataset.type->size != count)
    Fail(dataset.address, dataset.path, "dataspace too large");
  const Storage& storage = *dataset.storage;
  if (!storage.address) {
    if (count == 0) return {};
    Fail(dataset.address, dataset.path,
         "declares " + std::to_string(count) + " values but has no data stored (they would all be fill values)");
  }
  if (storage.size != expected)
    Fail(dataset.address, dataset.path,
         "stores " + std::to_string(storage.size) + " bytes, its shape needs " + std::to_string(count) + " × " +
             std::to_string(dataset.type->size) + " = " + std::to_string(expected));
  return Read(*storage.address, storage.size, dataset.path, "dataset values");
}

const File::Collection& File::HeapCollection(std::uint64_t address, const std::string& where) {
  if (const auto it = collections_.find(address); it != collections_.end()) return *it->second;
  const auto head = Read(address, 16, where, "global heap collection");
  if (std::memcmp(head.data(), "GCOL", 4) != 0 || head[4] != 1)
    Fail(address, where,
         "expected a version 1 global heap collection (signature GCOL) at byte " + std::to_string(address));
  const std::uint64_t size = LoadLe(&head[8], 8);
  if (size < 16) Fail(address, where, "global heap collection of " + std::to_string(size) + " bytes");
  // Collections never overlap; checking it keeps the work of parsing them bounded by the file size.
  if (address > end_ || size > end_ - address)
    Fail(address, where, "global heap collection of " + std::to_string(size) + " bytes lies past the end of the file");
  if (const auto next = collection_extents_.lower_bound(address);
      (next != collection_extents_.end() && next->first < address + size) ||
      (next != collection_extents_.begin() && std::prev(next)->second > address))
    Fail(address, where, "global heap collection at byte " + std::to_string(address) + " overlaps another");
  collection_extents_.emplace(address, address + size);
  const auto bytes = Read(address, size, where, "global heap collection");
  auto collection = std::make_unique<Collection>();
  std::uint64_t at = 16;
  // Objects follow each other (index, reference count, reserved, size, data padded to 8 bytes)
  // up to the free-space object, index 0, or to a tail too short for an object header.
  while (size - at >= 16) {
    const std::uint64_t index = LoadLe(&bytes[at], 2), object_size = LoadLe(&bytes[at + 8], 8);
    if (index == 0) break;
    if (object_size > size - at - 16)
      Fail(address + at, where,
           "global heap object " + std::to_string(index) + " of " + std::to_string(object_size) +
               " bytes overruns its collection");
    if (!collection->objects.emplace(index, Collection::Entry{address + at + 16, object_size}).second)
      Fail(address + at, where, "global heap object " + std::to_string(index) + " appears twice");
    at += 16 + (object_size + 7) / 8 * 8;
    if (at > size) break;
  }
  return *collections_.emplace(address, std::move(collection)).first->second;
}

std::string File::VlenString(const std::uint8_t* reference, std::uint64_t reference_offset, const std::string& where) {
  const std::uint64_t length = LoadLe(reference, 4), address = LoadLe(reference + 4, 8),
                      index = LoadLe(reference + 12, 4);
  if (length == 0) return {};
  if (length > limits_.max_string_bytes)
    Fail(reference_offset, where,
         "string of " + std::to_string(length) + " bytes (at most " + std::to_string(limits_.max_string_bytes) + ")");
  const Collection& collection = HeapCollection(address, where);
  const auto it = collection.objects.find(index);
  if (it == collection.objects.end())
    Fail(reference_offset, where,
         "string refers to global heap object " + std::to_string(index) + ", which collection " +
             std::to_string(address) + " does not hold");
  if (it->second.size != length)
    Fail(
        reference_offset, where,
        "string of " + std::to_string(length) + " bytes refers to a heap object of " + std::to_string(it->second.size));
  const auto bytes = Read(it->second.offset, length, where, "string");
  // As libhdf5 hands strings to C: up to the first NUL.
  const auto nul = std::find(bytes.begin(), bytes.end(), std::uint8_t{0});
  return std::string(bytes.begin(), nul);
}

}  // namespace facecap::prep::h5read
