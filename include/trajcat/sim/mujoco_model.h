#pragma once
/// MuJoCo handles: RAII ownership of mjModel / mjData, compiling MJCF text held in memory, and
/// error handlers that turn MuJoCo's errors and warnings into trajcat::Error instead of exit().
/// After a MuJoCo error an mjData is in an undefined state; reset it before stepping again.

#include <memory>
#include <string>

#include <mujoco/mujoco.h>

namespace trajcat::sim {

/// Points mju_user_error and mju_user_warning at handlers that throw trajcat::Error
/// ("MuJoCo error: ..." / "MuJoCo warning: ..."). Idempotent and thread-safe; every function in
/// this area that calls MuJoCo installs them first.
void install_mujoco_error_handlers();

struct ModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct DataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Compiles MJCF text without touching the file system (an in-memory VFS). `name` appears in
/// errors ("MJCF 'lift': ..."). Throws trajcat::Error with MuJoCo's compiler message.
ModelPtr compile_mjcf(const std::string& xml, const std::string& name);

/// mj_makeData wrapped; throws trajcat::Error when MuJoCo cannot allocate it.
DataPtr make_data(const mjModel* model);

/// Id of the named object; throws trajcat::Error naming the type and the name when absent.
int require_id(const mjModel* model, mjtObj type, const std::string& name);

}  // namespace trajcat::sim
