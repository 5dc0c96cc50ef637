#include "prep/hdf5_util.h"

namespace facecap::prep::h5 {

void Check(herr_t status, const std::string& what) {
  if (status < 0) throw IoError("HDF5: cannot " + what);
}

Hid StringType() {
  Hid type(H5Tcopy(H5T_C_S1), H5Tclose, "copy the string type");
  Check(H5Tset_size(type.get(), H5T_VARIABLE), "make a variable-length string type");
  Check(H5Tset_cset(type.get(), H5T_CSET_UTF8), "set UTF-8 on the string type");
  return type;
}

Hid Space(std::initializer_list<hsize_t> dims) {
  const std::vector<hsize_t> d(dims);
  return Hid(H5Screate_simple(static_cast<int>(d.size()), d.data(), nullptr), H5Sclose, "create a dataspace");
}

void WriteAttr(hid_t owner, const char* name, hid_t type, hid_t space, const void* data) {
  Hid attr(H5Acreate2(owner, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
           (std::string("create attribute ") + name).c_str());
  Check(H5Awrite(attr.get(), type, data), std::string("write attribute ") + name);
}

void AttrString(hid_t owner, const char* name, const std::string& value) {
  const Hid type = StringType();
  const Hid space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  const char* ptr = value.c_str();
  WriteAttr(owner, name, type.get(), space.get(), &ptr);
}

void AttrStrings(hid_t owner, const char* name, const std::vector<std::string>& values) {
  const Hid type = StringType();
  const Hid space = Space({values.size()});
  std::vector<const char*> ptrs;
  for (const auto& v : values) ptrs.push_back(v.c_str());
  WriteAttr(owner, name, type.get(), space.get(), ptrs.data());
}

void AttrDouble(hid_t owner, const char* name, double value) {
  const Hid space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  WriteAttr(owner, name, H5T_NATIVE_DOUBLE, space.get(), &value);
}

void AttrInt(hid_t owner, const char* name, int value) {
  const Hid space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  WriteAttr(owner, name, H5T_NATIVE_INT, space.get(), &value);
}

void AttrInts(hid_t owner, const char* name, const std::vector<int>& values) {
  const Hid space = Space({values.size()});
  WriteAttr(owner, name, H5T_NATIVE_INT, space.get(), values.data());
}

void Dataset(hid_t group, const char* name, hid_t file_type, hid_t memory_type, std::initializer_list<hsize_t> dims,
             const void* data) {
  const Hid space = Space(dims);
  Hid set(H5Dcreate2(group, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
          (std::string("create dataset ") + name).c_str());
  Check(H5Dwrite(set.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), std::string("write dataset ") + name);
}

}  // namespace facecap::prep::h5
