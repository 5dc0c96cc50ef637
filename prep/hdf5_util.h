#pragma once
// Small RAII and attribute/dataset helpers over the HDF5 C API for the corpus writer
// (docs/corpus-format.md). Every failure becomes IoError("HDF5: cannot <what>"). The reader does
// not use libhdf5: it parses the files itself, bounded (prep/h5_file.h).
#include <hdf5.h>

#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "core/error.h"

namespace facecap::prep::h5 {

// Owns one hid_t and closes it with the matching H5*close on destruction.
class Hid {
 public:
  using Closer = herr_t (*)(hid_t);
  Hid() = default;
  Hid(hid_t id, Closer closer, const char* what) : id_(id), closer_(closer) {
    if (id_ < 0) throw IoError(std::string("HDF5: cannot ") + what);
  }
  Hid(Hid&& other) noexcept : id_(std::exchange(other.id_, -1)), closer_(other.closer_) {}
  Hid& operator=(Hid&& other) noexcept {
    if (this != &other) {
      Reset();
      id_ = std::exchange(other.id_, -1);
      closer_ = other.closer_;
    }
    return *this;
  }
  Hid(const Hid&) = delete;
  Hid& operator=(const Hid&) = delete;
  ~Hid() { Reset(); }
  hid_t get() const { return id_; }
  // Closes now and reports failure (the file close is where HDF5 writes everything out).
  void Close(const char* what) {
    const herr_t status = id_ >= 0 ? closer_(id_) : 0;
    id_ = -1;
    if (status < 0) throw IoError(std::string("HDF5: cannot ") + what);
  }

 private:
  void Reset() {
    if (id_ >= 0) closer_(id_);
    id_ = -1;
  }
  hid_t id_ = -1;
  Closer closer_ = nullptr;
};

// Throws IoError("HDF5: cannot <what>") when status < 0.
void Check(herr_t status, const std::string& what);

// Silences HDF5's own stderr error stack for the scope: failures become IoError instead.
class QuietHdf5 {
 public:
  QuietHdf5() {
    H5Eget_auto2(H5E_DEFAULT, &func_, &data_);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  }
  ~QuietHdf5() { H5Eset_auto2(H5E_DEFAULT, func_, data_); }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
};

// Variable-length UTF-8 string type.
Hid StringType();
Hid Space(std::initializer_list<hsize_t> dims);
void WriteAttr(hid_t owner, const char* name, hid_t type, hid_t space, const void* data);
void AttrString(hid_t owner, const char* name, const std::string& value);
void AttrStrings(hid_t owner, const char* name, const std::vector<std::string>& values);
void AttrDouble(hid_t owner, const char* name, double value);
void AttrInt(hid_t owner, const char* name, int value);
void AttrInts(hid_t owner, const char* name, const std::vector<int>& values);
// A dataset stored as `file_type` (little-endian, fixed size), written from `memory_type`.
void Dataset(hid_t group, const char* name, hid_t file_type, hid_t memory_type, std::initializer_list<hsize_t> dims,
             const void* data);

}  // namespace facecap::prep::h5
