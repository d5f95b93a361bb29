// --device names (nn/device.h), the module's device, and optimizer state that follows its
// parameters after a checkpoint's archive is read onto the CPU.
#include "trajcat/nn/device.h"

#include <gtest/gtest.h>

#include <string>

#include <torch/cuda.h>
#include <torch/nn/modules/activation.h>
#include <torch/nn/modules/container/sequential.h>
#include <torch/nn/modules/linear.h>
#include <torch/optim/adamw.h>
#include <torch/serialize/input-archive.h>

#include "trajcat/core/error.h"
#include "trajcat/nn/archive.h"

namespace trajcat::nn {
namespace {

std::string error_of(const std::string& name) {
  try {
    parse_device(name);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DeviceTest, CpuIsAlwaysThere) {
  EXPECT_TRUE(parse_device("cpu").is_cpu());
  EXPECT_TRUE(module_device(*torch::nn::Linear(3, 2)).is_cpu());
  EXPECT_TRUE(module_device(*torch::nn::Sequential(torch::nn::ReLU(), torch::nn::Linear(3, 2)))
                  .is_cpu());  // the root has no parameters of its own
  EXPECT_TRUE(module_device(*torch::nn::Sequential(torch::nn::ReLU())).is_cpu());  // none at all
  const at::Tensor t = at::ones({2});
  EXPECT_TRUE(to_device(t, c10::kCPU).is_same(t));  // already there: no copy
  EXPECT_FALSE(to_device(at::Tensor(), c10::kCPU).defined());
}

TEST(DeviceTest, NamesThatAreNotDevicesAreRefusedWithTheFlag) {
  EXPECT_NE(error_of("gpu").find("--device 'gpu': not a device"), std::string::npos);
  EXPECT_NE(error_of("").find("not a device"), std::string::npos);
  EXPECT_NE(error_of("meta").find("cpu or cuda devices only"), std::string::npos);
}

TEST(DeviceTest, CudaNeedsACudaLibtorchAndAVisibleDevice) {
  if (!torch::cuda::is_available()) {
    EXPECT_NE(error_of("cuda").find("cannot use CUDA"), std::string::npos);
    EXPECT_NE(error_of("cuda:0").find("cannot use CUDA"), std::string::npos);
  } else {
    EXPECT_TRUE(parse_device("cuda").is_cuda());
    EXPECT_NE(error_of("cuda:99").find("CUDA device(s) visible"), std::string::npos);
  }
}

TEST(DeviceTest, LoadedOptimizerStateSitsWithItsParameters) {
  torch::nn::Linear layer(4, 3);
  torch::optim::AdamW optimizer(layer->parameters(), torch::optim::AdamWOptions(1e-2));
  layer->forward(torch::ones({2, 4})).sum().backward();
  optimizer.step();
  const std::string bytes = archive_bytes(optimizer);
  torch::optim::AdamW restored(layer->parameters(), torch::optim::AdamWOptions(1e-2));
  torch::serialize::InputArchive archive = read_archive(bytes, "test", "optimizer");
  restored.load(archive);
  move_optimizer_state_to_parameters(restored);
  ASSERT_EQ(restored.state().size(), 2u);
  for (const auto& [key, state] : restored.state()) {
    const auto& s = static_cast<const torch::optim::AdamWParamState&>(*state);
    EXPECT_TRUE(s.exp_avg().device().is_cpu()) << key;
    EXPECT_EQ(s.step(), 1) << key;
  }
  if (torch::cuda::is_available()) {  // the move itself, where a GPU is there
    layer->to(torch::kCUDA);
    move_optimizer_state_to_parameters(restored);
    for (const auto& [key, state] : restored.state()) {
      const auto& s = static_cast<const torch::optim::AdamWParamState&>(*state);
      EXPECT_TRUE(s.exp_avg().device().is_cuda()) << key;
    }
  }
}

}  // namespace
}  // namespace trajcat::nn
