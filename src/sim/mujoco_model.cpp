#include "trajcat/sim/mujoco_model.h"

#include <cstring>
#include <mutex>

#include "trajcat/core/error.h"

namespace trajcat::sim {
namespace {

void throw_mujoco_error(const char* message) { fail("MuJoCo error: {}", message); }
void throw_mujoco_warning(const char* message) { fail("MuJoCo warning: {}", message); }

struct VfsDeleter {
  void operator()(mjVFS* vfs) const {
    mj_deleteVFS(vfs);
    delete vfs;
  }
};

const char* object_type_name(mjtObj type) {
  switch (type) {
    case mjOBJ_BODY:
      return "body";
    case mjOBJ_JOINT:
      return "joint";
    case mjOBJ_GEOM:
      return "geom";
    case mjOBJ_SITE:
      return "site";
    case mjOBJ_CAMERA:
      return "camera";
    case mjOBJ_ACTUATOR:
      return "actuator";
    default:
      return "object";
  }
}

}  // namespace

void install_mujoco_error_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = throw_mujoco_warning;
  });
}

ModelPtr compile_mjcf(const std::string& xml, const std::string& name) {
  install_mujoco_error_handlers();
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);  // ~2 MB: never on the stack
  mj_defaultVFS(vfs.get());
  const std::string file = name + ".xml";
  TRAJCAT_CHECK(mj_makeEmptyFileVFS(vfs.get(), file.c_str(), static_cast<int>(xml.size())) == 0,
                "MJCF '{}': cannot create an in-memory file of {} bytes", name, xml.size());
  int index = mj_findFileVFS(vfs.get(), file.c_str());
  TRAJCAT_CHECK(index >= 0, "MJCF '{}': in-memory file not found after creation", name);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = {0};
  ModelPtr model(mj_loadXML(file.c_str(), vfs.get(), error, sizeof(error)));
  TRAJCAT_CHECK(model != nullptr, "MJCF '{}' does not compile: {}", name, error);
  return model;
}

DataPtr make_data(const mjModel* model) {
  install_mujoco_error_handlers();
  DataPtr data(mj_makeData(model));
  TRAJCAT_CHECK(data != nullptr, "MuJoCo could not allocate mjData (nq {}, nv {})", model->nq,
                model->nv);
  return data;
}

int require_id(const mjModel* model, mjtObj type, const std::string& name) {
  int id = mj_name2id(model, type, name.c_str());
  TRAJCAT_CHECK(id >= 0, "the MuJoCo model has no {} named '{}'", object_type_name(type), name);
  return id;
}

}  // namespace trajcat::sim
