// Corrupt dimensions must not make the HDF5 reader allocate what they declare (fuzzing found
// datasets declaring 0xcea00028c8 bytes in a 48 kB file): a dataset that promises far more
// data than the file stores for it is refused before any allocation (hdf5_handles.cpp).
#include <gtest/gtest.h>

#include <hdf5.h>

#include <string>

#include "support/test_support.h"
#include "trajcat/core/error.h"
#include "trajcat/data/robomimic_hdf5.h"

extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5"; }

namespace trajcat::data {
namespace {

using testing::ScratchDir;

/// A robomimic file whose demo_0/actions declares `rows` × 2 floats and stores none of them
/// (an extendible chunked dataset grown without writing: valid HDF5, an impossible promise).
std::string file_with_empty_actions(ScratchDir& dir, hsize_t rows) {
  Dataset ds;
  Episode e;
  e.actions = Array2f(5, 2, 0.5f);
  e.fs = 20.0;
  ds.episodes.push_back(e);
  const std::string path = dir.file("declared.hdf5");
  write_robomimic_hdf5(ds, path);
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  EXPECT_GE(file, 0);
  EXPECT_GE(H5Ldelete(file, "/data/demo_0/actions", H5P_DEFAULT), 0);
  hsize_t dims[2] = {1, 2}, max_dims[2] = {H5S_UNLIMITED, 2}, chunk[2] = {1024, 2};
  hid_t space = H5Screate_simple(2, dims, max_dims);
  hid_t props = H5Pcreate(H5P_DATASET_CREATE);
  H5Pset_chunk(props, 2, chunk);
  hid_t actions = H5Dcreate2(file, "/data/demo_0/actions", H5T_IEEE_F32LE, space, H5P_DEFAULT,
                             props, H5P_DEFAULT);
  EXPECT_GE(actions, 0);
  hsize_t grown[2] = {rows, 2};
  EXPECT_GE(H5Dset_extent(actions, grown), 0);
  H5Dclose(actions);
  H5Pclose(props);
  H5Sclose(space);
  H5Fclose(file);
  return path;
}

std::string read_error(const std::string& path, bool isolated) {
  LoadOptions o;
  try {
    if (isolated) {
      read_hdf5(path, o);
    } else {
      read_hdf5_in_process(path, o);
    }
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Hdf5DeclaredSizeTest, ADatasetDeclaringTerabytesIsRefusedBeforeAllocating) {
  ScratchDir dir;
  const std::string path = file_with_empty_actions(dir, hsize_t{1} << 40);  // 8 TiB of floats
  for (bool isolated : {false, true}) {
    const std::string error = read_error(path, isolated);
    EXPECT_NE(error.find("actions"), std::string::npos) << error;
    EXPECT_NE(error.find("but the file stores 0 bytes"), std::string::npos) << error;
    EXPECT_NE(error.find("corrupt"), std::string::npos) << error;
  }
}

TEST(Hdf5DeclaredSizeTest, SmallUnwrittenDatasetsStayReadable) {
  ScratchDir dir;
  // 1,000 rows of fill values: within the allowance, read as zeros (no dimension check fires).
  const std::string error = read_error(file_with_empty_actions(dir, 1000), false);
  EXPECT_EQ(error.find("but the file stores"), std::string::npos) << error;
}

}  // namespace
}  // namespace trajcat::data
