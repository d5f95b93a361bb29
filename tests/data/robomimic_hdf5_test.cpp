#include "trajcat/data/robomimic_hdf5.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>

#include "data/hdf5_handles.h"
#include "support/test_support.h"
#include "trajcat/core/atomic_file.h"
#include "trajcat/core/error.h"

// HDF5 1.10 leaks small buffers on some error paths when it parses corrupt metadata
// (FlippedBytesNeverCrash). The leak is inside the library, so sanitizer builds ignore it.
extern "C" const char* __lsan_default_suppressions() { return "leak:libhdf5"; }

namespace trajcat::data {
namespace {

using testing::error_of;

namespace fs = std::filesystem;
using trajcat::testing::ScratchDir;

// ---- fixtures written with the raw HDF5 API (layouts trajcat itself never writes) ----------

void write_raw(hid_t location, const std::string& name, hid_t file_type, hid_t memory_type,
               const std::vector<hsize_t>& dims, const void* values) {
  hdf5::Dataspace space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr));
  hdf5::Dataset dataset(H5Dcreate2(location, name.c_str(), file_type, space.get(), H5P_DEFAULT,
                                   H5P_DEFAULT, H5P_DEFAULT));
  ASSERT_TRUE(dataset.valid()) << name;
  ASSERT_GE(H5Dwrite(dataset.get(), memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, values), 0);
}

void write_doubles(hid_t location, const std::string& name, const std::vector<hsize_t>& dims,
                   const std::vector<double>& values) {
  write_raw(location, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, dims, values.data());
}

void write_fixed_string_attribute(hid_t object, const std::string& name, const std::string& value,
                                  H5T_str_t pad) {
  hdf5::Datatype type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), value.size() + 4);
  H5Tset_strpad(type.get(), pad);
  std::string padded = value + std::string(4, pad == H5T_STR_SPACEPAD ? ' ' : '\0');
  hdf5::Dataspace space(H5Screate(H5S_SCALAR));
  hdf5::Attribute attribute(
      H5Acreate2(object, name.c_str(), type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT));
  ASSERT_GE(H5Awrite(attribute.get(), type.get(), padded.data()), 0);
}

std::vector<double> ramp(size_t n, double scale) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = scale * static_cast<double>(i) + 0.1;
  return v;
}

/// Old robosuite layout: demos demo_1, demo_10, demo_2 (created out of order), float64 data,
/// attrs env (fixed-length string) and env_info (variable-length), no rate.
std::string write_robosuite_fixture(const ScratchDir& dir) {
  std::string path = dir.file("robosuite.hdf5");
  hdf5::File file = hdf5::create_file(path);
  hdf5::Group data = hdf5::create_group(file.get(), "data");
  write_fixed_string_attribute(data.get(), "env", "Lift", H5T_STR_SPACEPAD);
  hdf5::write_string_attribute(data.get(), "env_info",
                               R"({"env_name": "Lift", "robots": "Panda"})");
  for (int number : {1, 10, 2}) {
    hdf5::Group demo = hdf5::create_group(data.get(), "demo_" + std::to_string(number));
    hsize_t t = static_cast<hsize_t>(3 + number);
    write_doubles(demo.get(), "actions", {t, 7}, ramp(t * 7, number));
    write_doubles(demo.get(), "states", {t, 5}, ramp(t * 5, -number));
    write_doubles(demo.get(), "joint_torques", {t, 7}, ramp(t * 7, 0.5));
  }
  hdf5::close_file(file, path);
  return path;
}

/// A robomimic-style file: env_args with control_freq, obs group with an image and an int
/// stream, int64 dones, num_samples.
std::string write_robomimic_fixture(const ScratchDir& dir, int64_t num_samples = 4,
                                    hsize_t obs_rows = 4) {
  std::string path = dir.file("robomimic.hdf5");
  hdf5::File file = hdf5::create_file(path);
  hdf5::Group data = hdf5::create_group(file.get(), "data");
  hdf5::write_string_attribute(
      data.get(), "env_args",
      R"({"env_name": "PickPlaceCan", "type": 1, "env_kwargs": {"control_freq": 20}})");
  hdf5::write_int_attribute(data.get(), "total", 4);
  hdf5::Group demo = hdf5::create_group(data.get(), "demo_0");
  hdf5::write_int_attribute(demo.get(), "num_samples", num_samples);
  write_doubles(demo.get(), "actions", {4, 7}, ramp(28, 1.0));
  std::vector<int64_t> dones = {0, 0, 0, 1};
  write_raw(demo.get(), "dones", H5T_STD_I64LE, H5T_NATIVE_INT64, {4}, dones.data());
  hdf5::Group obs = hdf5::create_group(demo.get(), "obs");
  write_doubles(obs.get(), "robot0_eef_pos", {obs_rows, 3}, ramp(obs_rows * 3, 2.0));
  std::vector<int32_t> counts = {5, 6, 7, 8};
  write_raw(obs.get(), "count", H5T_STD_I32BE, H5T_NATIVE_INT32, {4}, counts.data());
  std::vector<uint8_t> image(4 * 2 * 2 * 3, 7);
  write_raw(obs.get(), "agentview_image", H5T_STD_U8LE, H5T_NATIVE_UINT8, {4, 2, 2, 3},
            image.data());
  hdf5::close_file(file, path);
  return path;
}

// ---- random episodes -----------------------------------------------------------------------

Array2f random_matrix(std::mt19937& rng, int64_t rows, int64_t cols) {
  std::normal_distribution<float> normal(0.0f, 3.0f);
  Array2f m(rows, cols);
  for (float& v : m.values) v = normal(rng);
  return m;
}

Dataset random_dataset(uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int64_t> length(1, 60);
  const double rates[] = {10.0, 20.0, 15.5, 30.0};
  const ActionKind kinds[] = {ActionKind::kAbsolute, ActionKind::kDelta, ActionKind::kGripper};
  Dataset ds;
  for (int i = 0; i < 6; ++i) {
    Episode e;
    int64_t t = length(rng);
    e.actions = random_matrix(rng, t, 5);
    e.fs = rates[i % 4];
    e.index = 100 + i;
    e.source = "memory-source-" + std::to_string(i);
    e.task = i == 2 ? "" : "task " + std::to_string(i % 3);
    if (i % 2 == 0) {
      for (int d = 0; d < 5; ++d) e.action_kinds.push_back(kinds[(d + i) % 3]);
    }
    if (i % 3 != 1) e.action_names = {"x", "y", "z", "yaw", "gripper"};
    e.observations["robot0_eef_pos"] = random_matrix(rng, t, 3);
    if (i % 2 == 1) e.observations["rewards"] = random_matrix(rng, t, 1);
    if (i == 3) e.observations["states"] = random_matrix(rng, t, 1);
    if (i == 4) e.observations["joint_torques"] = random_matrix(rng, t, 7);
    if (i == 0) {
      e.metadata["env_args"] = R"({"env_name": "Lift", "type": 1, "env_kwargs": {}})";
      e.metadata["note"] = "first";
    }
    ds.episodes.push_back(std::move(e));
  }
  // Values a lossy path would not keep bit-exact.
  Array2f& a = ds.episodes[1].actions;
  a.values[0] = -0.0f;
  a.values[1] = std::numeric_limits<float>::denorm_min();
  a.values[2] = std::numeric_limits<float>::max();
  a.values[3] = std::numeric_limits<float>::quiet_NaN();
  a.values[4] = -std::numeric_limits<float>::infinity();
  return ds;
}

void expect_bit_equal(const Array2f& got, const Array2f& want, const std::string& what) {
  ASSERT_EQ(got.rows, want.rows) << what;
  ASSERT_EQ(got.cols, want.cols) << what;
  ASSERT_EQ(got.values.size(), want.values.size()) << what;
  EXPECT_EQ(std::memcmp(got.values.data(), want.values.data(), want.values.size() * sizeof(float)),
            0)
      << what << " differs";
}

LoadOptions with_fs(double fs) {
  LoadOptions o;
  o.fs = fs;
  return o;
}

std::vector<std::string> directory_listing(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) names.push_back(entry.path().filename());
  std::sort(names.begin(), names.end());
  return names;
}

// ---- round trip ----------------------------------------------------------------------------

TEST(RobomimicHdf5Test, RoundTripIsBitExact) {
  ScratchDir dir;
  Dataset original = random_dataset(7);
  std::string path = dir.file("out.hdf5");
  write_robomimic_hdf5(original, path);
  std::string file_env_args;
  {
    hdf5::File file = hdf5::open_file(path);
    hdf5::Group data = hdf5::open_group(file.get(), "data");
    // Mixed rates: no file-level fs; per-demo fs carries each rate.
    EXPECT_FALSE(hdf5::read_number_attribute(data.get(), "fs").has_value());
    EXPECT_EQ(hdf5::read_number_attribute(data.get(), "total").value(), original.num_frames());
    EXPECT_EQ(hdf5::read_string_attribute(data.get(), "trajcat_version").value(), "0.1.0");
    file_env_args = hdf5::read_string_attribute(data.get(), "env_args").value();
    EXPECT_EQ(file_env_args, R"({"env_kwargs":{},"env_name":"Lift","type":1})");
  }
  Dataset read = read_hdf5(path, {});
  EXPECT_EQ(read.format, "robomimic-hdf5");
  ASSERT_EQ(read.episodes.size(), original.episodes.size());
  for (size_t i = 0; i < original.episodes.size(); ++i) {
    const Episode& want = original.episodes[i];
    const Episode& got = read.episodes[i];
    SCOPED_TRACE("episode " + std::to_string(i));
    expect_bit_equal(got.actions, want.actions, "actions");
    ASSERT_EQ(got.observations.size(), want.observations.size());
    for (const auto& [name, stream] : want.observations) {
      ASSERT_TRUE(got.observations.count(name)) << name;
      expect_bit_equal(got.observations.at(name), stream, name);
    }
    EXPECT_EQ(got.fs, want.fs);
    EXPECT_EQ(got.action_kinds, want.action_kinds);
    EXPECT_EQ(got.action_names, want.action_names);
    EXPECT_EQ(got.task, want.task);
    EXPECT_EQ(got.source, path);
    EXPECT_EQ(got.index, static_cast<int64_t>(i));
    auto metadata = want.metadata;
    metadata["demo"] = "demo_" + std::to_string(i);
    metadata["original_source"] = want.source;
    if (!metadata.count("env_args")) metadata["env_args"] = file_env_args;
    EXPECT_EQ(got.metadata, metadata);
  }
}

TEST(RobomimicHdf5Test, UniformRateIsRecordedForRobomimic) {
  ScratchDir dir;
  Dataset ds = random_dataset(11);
  for (auto& e : ds.episodes) {
    e.fs = 20.0;
    e.metadata.clear();
  }
  std::string path = dir.file("uniform.hdf5");
  write_robomimic_hdf5(ds, path);
  hdf5::File file = hdf5::open_file(path);
  hdf5::Group data = hdf5::open_group(file.get(), "data");
  EXPECT_EQ(hdf5::read_number_attribute(data.get(), "fs").value(), 20.0);
  EXPECT_EQ(hdf5::read_string_attribute(data.get(), "env_args").value(),
            R"({"env_kwargs":{"control_freq":20.0},"env_name":"task 0","type":2})");
  hdf5::Group demo = hdf5::open_group(data.get(), "demo_1");
  EXPECT_EQ(hdf5::read_number_attribute(demo.get(), "num_samples").value(),
            ds.episodes[1].num_frames());
  EXPECT_EQ(hdf5::dataset_shape(hdf5::open_dataset(demo.get(), "rewards").get()),
            (std::vector<int64_t>{ds.episodes[1].num_frames()}));
  EXPECT_EQ(hdf5::object_kind(demo.get(), "obs/robot0_eef_pos"), hdf5::ObjectKind::kDataset);

  EXPECT_EQ(read_hdf5(path, with_fs(20.0)).episodes.size(), ds.episodes.size());
  std::string message = error_of([&] { read_hdf5(path, with_fs(10.0)); });
  EXPECT_NE(message.find("records a rate of 20 Hz but 10 Hz was given"), std::string::npos)
      << message;
}

TEST(RobomimicHdf5Test, MixedRatesConflictWithGivenRate) {
  ScratchDir dir;
  std::string path = dir.file("mixed.hdf5");
  write_robomimic_hdf5(random_dataset(3), path);
  std::string message = error_of([&] { read_hdf5(path, with_fs(10.0)); });
  EXPECT_NE(message.find("/data/demo_1: the file records a rate of 20 Hz"), std::string::npos)
      << message;
}

TEST(RobomimicHdf5Test, SelectionReadsOnlyChosenDemos) {
  ScratchDir dir;
  Dataset original = random_dataset(5);
  std::string path = dir.file("sel.hdf5");
  write_robomimic_hdf5(original, path);
  LoadOptions options;
  options.episodes = EpisodeSelection::parse("1,3-4");
  Dataset read = read_hdf5(path, options);
  ASSERT_EQ(read.episodes.size(), 3u);
  EXPECT_EQ(read.episodes[0].index, 1);
  EXPECT_EQ(read.episodes[2].index, 4);
  expect_bit_equal(read.episodes[1].actions, original.episodes[3].actions, "demo_3");

  options.episodes = EpisodeSelection::parse("6");
  std::string message = error_of([&] { read_hdf5(path, options); });
  EXPECT_NE(message.find("only 6 exist"), std::string::npos) << message;

  LoadOptions no_obs;
  no_obs.load_observations = false;
  EXPECT_TRUE(read_hdf5(path, no_obs).episodes[0].observations.empty());
}

// ---- atomic writes -------------------------------------------------------------------------

TEST(RobomimicHdf5Test, FailedWriteLeavesNoFileAndKeepsTheOldOne) {
  ScratchDir dir;
  Dataset ds = random_dataset(9);
  ds.episodes[3].observations["bad/name"] = Array2f(ds.episodes[3].num_frames(), 1);
  std::string path = dir.file("out.hdf5");
  std::string message = error_of([&] { write_robomimic_hdf5(ds, path); });
  EXPECT_NE(message.find("cannot write '" + path + "'"), std::string::npos) << message;
  EXPECT_NE(message.find("observation stream 'bad/name'"), std::string::npos) << message;
  EXPECT_TRUE(directory_listing(dir.path()).empty());

  write_file_atomic(path, "previous contents");
  EXPECT_THROW(write_robomimic_hdf5(ds, path), Error);
  EXPECT_EQ(read_file(path), "previous contents");
  EXPECT_EQ(directory_listing(dir.path()), std::vector<std::string>{"out.hdf5"});

  EXPECT_THROW(write_robomimic_hdf5(random_dataset(1), dir.file("missing/out.hdf5")), Error);
  EXPECT_THROW(write_robomimic_hdf5(Dataset{}, dir.file("empty.hdf5")), Error);
  EXPECT_EQ(directory_listing(dir.path()), std::vector<std::string>{"out.hdf5"});
}

// RobomimicWriter, episode by episode (convert's streaming path), writes the file
// write_robomimic_hdf5 writes, and leaves nothing when it is not committed.
TEST(RobomimicWriterTest, EpisodeByEpisodeIsTheSameFile) {
  ScratchDir dir;
  Dataset original = random_dataset(11);
  write_robomimic_hdf5(original, dir.file("whole.hdf5"));
  {
    RobomimicWriter writer(dir.file("streamed.hdf5"));
    for (const Episode& e : original.episodes) writer.add(e);
    writer.commit();
  }
  Dataset whole = read_hdf5(dir.file("whole.hdf5"), {});
  Dataset streamed = read_hdf5(dir.file("streamed.hdf5"), {});
  ASSERT_EQ(streamed.episodes.size(), whole.episodes.size());
  for (size_t i = 0; i < whole.episodes.size(); ++i) {
    SCOPED_TRACE("episode " + std::to_string(i));
    expect_bit_equal(streamed.episodes[i].actions, whole.episodes[i].actions, "actions");
    EXPECT_EQ(streamed.episodes[i].observations.size(), whole.episodes[i].observations.size());
    EXPECT_EQ(streamed.episodes[i].task, whole.episodes[i].task);
    EXPECT_EQ(streamed.episodes[i].fs, whole.episodes[i].fs);
  }
  for (const char* name : {"whole.hdf5", "streamed.hdf5"}) {
    hdf5::File file = hdf5::open_file(dir.file(name));
    hdf5::Group data = hdf5::open_group(file.get(), "data");
    EXPECT_EQ(hdf5::read_number_attribute(data.get(), "total").value(), original.num_frames());
    EXPECT_EQ(hdf5::read_string_attribute(data.get(), "env_args").value(),
              R"({"env_kwargs":{},"env_name":"Lift","type":1})");
  }
}

TEST(RobomimicWriterTest, UncommittedOrFailedWritesLeaveNothing) {
  ScratchDir dir;
  Dataset ds = random_dataset(12);
  const std::string path = dir.file("out.hdf5");
  write_file_atomic(path, "previous contents");
  {
    RobomimicWriter writer(path);
    writer.add(ds.episodes[0]);
    writer.add(ds.episodes[1]);
  }  // an error on the way: never committed
  EXPECT_EQ(read_file(path), "previous contents");
  EXPECT_EQ(directory_listing(dir.path()), std::vector<std::string>{"out.hdf5"});

  Episode wider = ds.episodes[1];
  wider.actions = Array2f(wider.num_frames(), ds.episodes[0].action_dim() + 1);
  std::string message = error_of([&] {
    RobomimicWriter writer(path);
    writer.add(ds.episodes[0]);
    writer.add(wider);
  });
  EXPECT_NE(message.find("cannot write '" + path + "'"), std::string::npos) << message;
  EXPECT_NE(message.find("differs from"), std::string::npos) << message;
  EXPECT_EQ(read_file(path), "previous contents");
  EXPECT_THROW(RobomimicWriter(dir.file("missing/out.hdf5")), Error);
  EXPECT_THROW(RobomimicWriter(dir.file("empty.hdf5")).commit(), Error);  // no episodes
  EXPECT_EQ(directory_listing(dir.path()), std::vector<std::string>{"out.hdf5"});
}

// ---- other layouts -------------------------------------------------------------------------

TEST(RobomimicHdf5Test, ReadsOldRobosuiteLayout) {
  ScratchDir dir;
  std::string path = write_robosuite_fixture(dir);
  Dataset ds = read_hdf5(path, with_fs(20.0));
  EXPECT_EQ(ds.format, "robosuite-hdf5");
  ASSERT_EQ(ds.episodes.size(), 3u);
  const int numbers[] = {1, 2, 10};
  for (size_t i = 0; i < 3; ++i) {
    const Episode& e = ds.episodes[i];
    int n = numbers[i];
    SCOPED_TRACE(n);
    EXPECT_EQ(e.metadata.at("demo"), "demo_" + std::to_string(n));
    EXPECT_EQ(e.index, static_cast<int64_t>(i));
    EXPECT_EQ(e.fs, 20.0);
    EXPECT_EQ(e.task, "Lift");
    EXPECT_EQ(e.metadata.at("env_args"), R"({"env_name": "Lift", "robots": "Panda"})");
    ASSERT_EQ(e.num_frames(), 3 + n);
    ASSERT_EQ(e.action_dim(), 7);
    std::vector<double> want = ramp(static_cast<size_t>((3 + n) * 7), n);
    for (size_t k = 0; k < want.size(); ++k) {
      ASSERT_EQ(e.actions.values[k], static_cast<float>(want[k])) << k;
    }
    EXPECT_EQ(e.observations.at("states").cols, 5);
    EXPECT_EQ(e.observations.at("joint_torques").cols, 7);
    EXPECT_EQ(e.observations.at("states").values[5], static_cast<float>(-n * 5.0 + 0.1));
  }
  std::string message = error_of([&] { read_hdf5(path, {}); });
  EXPECT_NE(message.find("'" + path + "' records no control rate"), std::string::npos) << message;
  EXPECT_NE(message.find("--fs"), std::string::npos) << message;
  LoadOptions unknown_rate;
  unknown_rate.require_rate = false;
  EXPECT_EQ(read_hdf5(path, unknown_rate).episodes[2].fs, 0.0);
}

TEST(RobomimicHdf5Test, ReadsRobomimicLayoutWithControlFreq) {
  ScratchDir dir;
  std::string path = write_robomimic_fixture(dir);
  Dataset ds = read_hdf5(path, {});
  ASSERT_EQ(ds.episodes.size(), 1u);
  const Episode& e = ds.episodes[0];
  EXPECT_EQ(e.fs, 20.0);
  EXPECT_EQ(e.task, "PickPlaceCan");
  EXPECT_EQ(e.observations.size(), 3u);  // robot0_eef_pos, count, dones
  EXPECT_EQ(e.observations.at("robot0_eef_pos").cols, 3);
  EXPECT_EQ(e.observations.at("count").values, (std::vector<float>{5, 6, 7, 8}));
  EXPECT_EQ(e.observations.at("dones").values, (std::vector<float>{0, 0, 0, 1}));
  // robomimic's uint8 camera frames are an image stream (unchanged, uncompressed here).
  ASSERT_EQ(e.images.count("agentview_image"), 1u);
  EXPECT_EQ(shape_text(e.images.at("agentview_image")), "[4, 2, 2, 3]");
  EXPECT_EQ(e.images.at("agentview_image").pixels, std::vector<uint8_t>(48, 7));
  EXPECT_FALSE(e.metadata.count("skipped_obs"));
  EXPECT_FALSE(e.observations.count("joint_torques"));
  LoadOptions key;
  key.action_key = "obs/robot0_eef_pos";
  EXPECT_EQ(read_hdf5(path, key).episodes[0].action_dim(), 3);
}

TEST(RobomimicHdf5Test, InconsistentFilesNameDemoAndField) {
  ScratchDir dir;
  std::string path = write_robomimic_fixture(dir, /*num_samples=*/5);
  std::string message = error_of([&] { read_hdf5(path, {}); });
  EXPECT_NE(message.find("/data/demo_0: attribute num_samples is 5 but 'actions' has 4 rows"),
            std::string::npos)
      << message;

  ScratchDir dir2;
  path = write_robomimic_fixture(dir2, 4, /*obs_rows=*/3);
  message = error_of([&] { read_hdf5(path, {}); });
  EXPECT_NE(message.find("/data/demo_0: 'obs/robot0_eef_pos' has 3 rows but actions has 4"),
            std::string::npos)
      << message;
  LoadOptions no_obs;
  no_obs.load_observations = false;
  EXPECT_EQ(read_hdf5(path, no_obs).episodes.size(), 1u);
}

TEST(RobomimicHdf5Test, StructuralErrors) {
  ScratchDir dir;
  auto make = [&](const std::string& name, const std::function<void(hid_t)>& fill) {
    std::string path = dir.file(name);
    hdf5::File file = hdf5::create_file(path);
    fill(file.get());
    hdf5::close_file(file, path);
    return path;
  };
  std::string no_data = make("no_data.hdf5", [](hid_t f) { hdf5::create_group(f, "other"); });
  EXPECT_NE(error_of([&] { read_hdf5(no_data, {}); }).find("no /data group"), std::string::npos);

  std::string no_demos = make("no_demos.hdf5", [](hid_t f) {
    hdf5::Group data = hdf5::create_group(f, "data");
    hdf5::create_group(data.get(), "mask");
  });
  EXPECT_NE(error_of([&] { read_hdf5(no_demos, {}); }).find("holds no demo_N groups"),
            std::string::npos);

  auto with_actions = [&](const std::string& name, const std::vector<hsize_t>& dims) {
    return make(name, [&](hid_t f) {
      hdf5::Group data = hdf5::create_group(f, "data");
      hdf5::write_double_attribute(data.get(), "fs", 10.0);
      hdf5::Group demo = hdf5::create_group(data.get(), "demo_0");
      size_t n = 1;
      for (hsize_t d : dims) n *= d;
      write_doubles(demo.get(), "actions", dims, ramp(n, 1.0));
    });
  };
  std::string message = error_of([&] { read_hdf5(with_actions("a3.hdf5", {4, 2, 3}), {}); });
  EXPECT_NE(message.find("/data/demo_0: 'actions' should be a 2-D dataset [T, D], got shape "
                         "[4, 2, 3]"),
            std::string::npos)
      << message;
  message = error_of([&] { read_hdf5(with_actions("a1.hdf5", {4}), {}); });
  EXPECT_NE(message.find("got shape [4]"), std::string::npos) << message;

  std::string no_actions = make("no_actions.hdf5", [](hid_t f) {
    hdf5::Group data = hdf5::create_group(f, "data");
    hdf5::create_group(data.get(), "demo_0");
  });
  message = error_of([&] { read_hdf5(no_actions, with_fs(5)); });
  EXPECT_NE(message.find("'" + no_actions + "' /data/demo_0: no 'actions' dataset"),
            std::string::npos)
      << message;

  std::string text = dir.file("text.hdf5");
  write_file_atomic(text, "this is not hdf5\n");
  message = error_of([&] { read_hdf5(text, {}); });
  EXPECT_NE(message.find("'" + text + "' is not an HDF5 file"), std::string::npos) << message;
  message = error_of([&] { read_hdf5(dir.file("absent.hdf5"), {}); });
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
}

TEST(RobomimicHdf5Test, BadAttributesAreErrors) {
  ScratchDir dir;
  std::string path = dir.file("attrs.hdf5");
  {
    hdf5::File file = hdf5::create_file(path);
    hdf5::Group data = hdf5::create_group(file.get(), "data");
    hdf5::write_string_attribute(data.get(), "fs", "twenty");
    hdf5::Group demo = hdf5::create_group(data.get(), "demo_0");
    write_doubles(demo.get(), "actions", {2, 2}, ramp(4, 1.0));
    hdf5::close_file(file, path);
  }
  std::string message = error_of([&] { read_hdf5(path, {}); });
  EXPECT_NE(message.find("/data: attribute 'fs' should be a number, got string"), std::string::npos)
      << message;

  std::string kinds = dir.file("kinds.hdf5");
  {
    hdf5::File file = hdf5::create_file(kinds);
    hdf5::Group data = hdf5::create_group(file.get(), "data");
    hdf5::Group demo = hdf5::create_group(data.get(), "demo_0");
    write_doubles(demo.get(), "actions", {2, 2}, ramp(4, 1.0));
    hdf5::write_string_attribute(demo.get(), "action_kinds", R"(["absolute", "sideways"])");
    hdf5::close_file(file, kinds);
  }
  message = error_of([&] { read_hdf5(kinds, with_fs(10)); });
  EXPECT_NE(message.find("/data/demo_0: attribute 'action_kinds': unknown action kind 'sideways'"),
            std::string::npos)
      << message;
}

TEST(Hdf5HandlesTest, ReadsFixedAndVariableStrings) {
  ScratchDir dir;
  std::string path = dir.file("strings.hdf5");
  {
    hdf5::File file = hdf5::create_file(path);
    hdf5::Group g = hdf5::create_group(file.get(), "g");
    write_fixed_string_attribute(g.get(), "null_padded", "abc", H5T_STR_NULLPAD);
    write_fixed_string_attribute(g.get(), "space_padded", "abc", H5T_STR_SPACEPAD);
    hdf5::write_string_attribute(g.get(), "variable", "héllo");
    hdf5::write_string_attribute(g.get(), "empty", "");
    hdf5::write_int_attribute(g.get(), "count", 42);
    hdf5::close_file(file, path);
  }
  hdf5::File file = hdf5::open_file(path);
  hdf5::Group g = hdf5::open_group(file.get(), "g");
  EXPECT_EQ(hdf5::read_string_attribute(g.get(), "null_padded").value(), "abc");
  EXPECT_EQ(hdf5::read_string_attribute(g.get(), "space_padded").value(), "abc");
  EXPECT_EQ(hdf5::read_string_attribute(g.get(), "variable").value(), "héllo");
  EXPECT_EQ(hdf5::read_string_attribute(g.get(), "empty").value(), "");
  EXPECT_FALSE(hdf5::read_string_attribute(g.get(), "absent").has_value());
  EXPECT_EQ(hdf5::read_number_attribute(g.get(), "count").value(), 42.0);
  std::string message = error_of([&] { hdf5::read_string_attribute(g.get(), "count"); });
  EXPECT_EQ(message, "'" + path + "' /g: attribute 'count' should be a string, got integer");
  message = error_of([&] { hdf5::open_group(g.get(), "missing"); });
  EXPECT_NE(message.find("'" + path + "' /g/missing: cannot open group"), std::string::npos)
      << message;
}

// ---- corrupt files -------------------------------------------------------------------------

/// Reads `path`; returns "" on success, the message on trajcat::Error. Any other exception
/// fails the test (and a crash ends it).
std::string try_read(const std::string& path) {
  try {
    read_hdf5(path, {});
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "non-trajcat exception: " << e.what();
  }
  return "";
}

TEST(RobomimicHdf5Test, TruncatedFilesAreClearErrors) {
  ScratchDir dir;
  std::string path = dir.file("whole.hdf5");
  write_robomimic_hdf5(random_dataset(21), path);
  std::string bytes = read_file(path);
  const size_t size = bytes.size();
  for (size_t keep : {size_t{0}, size_t{1}, size_t{7}, size_t{8}, size_t{64}, size_t{512}, size / 4,
                      size / 2, size - 4096, size - 100, size - 1}) {
    SCOPED_TRACE(keep);
    std::string cut = dir.file("cut.hdf5");
    write_file_atomic(cut, bytes.substr(0, keep));
    std::string message = try_read(cut);
    EXPECT_NE(message.find("'" + cut + "'"), std::string::npos) << message;
    EXPECT_TRUE(message.find("truncated or corrupt") != std::string::npos ||
                message.find("not an HDF5 file") != std::string::npos)
        << message;
  }
}

TEST(RobomimicHdf5Test, FlippedBytesNeverCrash) {
  ScratchDir dir;
  std::string path = dir.file("whole.hdf5");
  write_robomimic_hdf5(random_dataset(22), path);
  const std::string bytes = read_file(path);
  std::mt19937 rng(1234);
  std::uniform_int_distribution<size_t> offset(0, bytes.size() - 1);
  int errors = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::string copy = bytes;
    // The first trials hit the metadata at the start of the file; the rest anywhere.
    size_t at = trial < 100 ? static_cast<size_t>(trial) * 7 % 2048 : offset(rng);
    copy[at] = static_cast<char>(copy[at] ^ (1 << (trial % 8)));
    std::string flipped = dir.file("flipped.hdf5");
    write_file_atomic(flipped, copy);
    if (!try_read(flipped).empty()) ++errors;
  }
  std::printf("byte flips: %d of 300 were reported as errors, the rest read (data bytes)\n",
              errors);
  EXPECT_GT(errors, 0);
}

// ---- real robosuite demos ------------------------------------------------------------------

struct DemoExpectation {
  const char* folder;
  const char* task;
  int64_t frames;
  int64_t dim;
};

TEST(RobosuiteDemosTest, ReadsEveryTaskAt20Hz) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  const DemoExpectation expected[] = {
      {"door", "Door", 261, 7},
      {"lift", "Lift", 412, 7},
      {"nut-assembly", "NutAssembly", 1036, 7},
      {"pick-place", "PickPlace", 1482, 7},
      {"stack", "Stack", 532, 7},
      {"wipe", "Wipe", 174, 6},
  };
  for (const auto& want : expected) {
    std::string path =
        trajcat::testing::shared_data(std::string("robosuite-demos/") + want.folder + "/demo.hdf5");
    SCOPED_TRACE(path);
    Dataset ds = read_hdf5(path, with_fs(20.0));
    ASSERT_EQ(ds.episodes.size(), 1u);
    const Episode& e = ds.episodes[0];
    std::printf(
        "%-13s task %-12s demos %zu frames %4lld action dim %lld states %lld "
        "joint_torques %lld (%.1f s at 20 Hz)\n",
        want.folder, e.task.c_str(), ds.episodes.size(), static_cast<long long>(e.num_frames()),
        static_cast<long long>(e.action_dim()),
        static_cast<long long>(e.observations.at("states").cols),
        static_cast<long long>(e.observations.at("joint_torques").cols), e.duration_s());
    EXPECT_EQ(e.num_frames(), want.frames);
    EXPECT_EQ(e.action_dim(), want.dim);
    EXPECT_EQ(e.task, want.task);
    EXPECT_EQ(e.fs, 20.0);
    EXPECT_EQ(e.metadata.at("demo"), "demo_1");
    EXPECT_NE(e.metadata.at("env_args").find("OSC_POSE"), std::string::npos);
    EXPECT_NO_THROW(ds.validate());
  }
}

TEST(RobosuiteDemosTest, ValuesMatchH5dump) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  Dataset lift =
      read_hdf5(trajcat::testing::shared_data("robosuite-demos/lift/demo.hdf5"), with_fs(20.0));
  const float* first = lift.episodes[0].actions.row(0);
  EXPECT_EQ(first[6], -1.0f);  // gripper open
  EXPECT_EQ(first[0], 0.0f);
  Dataset wipe =
      read_hdf5(trajcat::testing::shared_data("robosuite-demos/wipe/demo.hdf5"), with_fs(20.0));
  const float* last = wipe.episodes[0].actions.row(173);
  const float want[] = {-0.132857f, 0.197143f, -0.647143f, 0.106071f, 0.263571f, -0.0353571f};
  for (int d = 0; d < 6; ++d) EXPECT_NEAR(last[d], want[d], 1e-6) << d;
}

TEST(RobosuiteDemosTest, RateIsRequiredUnlessInspecting) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  std::string path = trajcat::testing::shared_data("robosuite-demos/lift/demo.hdf5");
  std::string message = error_of([&] { read_hdf5(path, {}); });
  EXPECT_NE(message.find("records no control rate"), std::string::npos) << message;
  EXPECT_NE(message.find("--fs"), std::string::npos) << message;
  // A command whose --fs means something else names its own rate flag.
  LoadOptions eval_recon;
  eval_recon.rate_flag = "--input-fs";
  message = error_of([&] { read_hdf5(path, eval_recon); });
  EXPECT_NE(message.find("pass the rate with --input-fs <Hz>"), std::string::npos) << message;
  LoadOptions inspect;
  inspect.require_rate = false;
  Dataset ds = read_hdf5(path, inspect);
  EXPECT_EQ(ds.episodes[0].fs, 0.0);
  EXPECT_NO_THROW(ds.validate(/*require_rate=*/false));
}

TEST(RobosuiteDemosTest, ConvertedDemoRoundTrips) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  ScratchDir dir;
  Dataset lift =
      read_hdf5(trajcat::testing::shared_data("robosuite-demos/stack/demo.hdf5"), with_fs(20.0));
  std::string out = dir.file("stack.hdf5");
  write_robomimic_hdf5(lift, out);
  Dataset back = read_hdf5(out, {});
  ASSERT_EQ(back.episodes.size(), 1u);
  EXPECT_EQ(back.format, "robomimic-hdf5");
  EXPECT_EQ(back.episodes[0].fs, 20.0);
  EXPECT_EQ(back.episodes[0].task, "Stack");
  expect_bit_equal(back.episodes[0].actions, lift.episodes[0].actions, "actions");
  for (const auto& [name, stream] : lift.episodes[0].observations) {
    expect_bit_equal(back.episodes[0].observations.at(name), stream, name);
  }
  EXPECT_EQ(back.episodes[0].metadata.at("env_args"), lift.episodes[0].metadata.at("env_args"));
}

TEST(RobosuiteDemosTest, DeltaControllerGivesDeltaAndGripperKinds) {
  TRAJCAT_REQUIRE_SHARED_DATA();
  Dataset lift =
      read_hdf5(trajcat::testing::shared_data("robosuite-demos/lift/demo.hdf5"), with_fs(20.0));
  std::vector<ActionKind> want(6, ActionKind::kDelta);
  want.push_back(ActionKind::kGripper);
  EXPECT_EQ(lift.episodes[0].action_kinds, want);
  // Wipe's robot has no gripper: six delta dimensions only.
  Dataset wipe =
      read_hdf5(trajcat::testing::shared_data("robosuite-demos/wipe/demo.hdf5"), with_fs(20.0));
  EXPECT_EQ(wipe.episodes[0].action_kinds, std::vector<ActionKind>(6, ActionKind::kDelta));
}

}  // namespace
}  // namespace trajcat::data
