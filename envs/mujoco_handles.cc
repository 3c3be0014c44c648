#include "envs/mujoco_handles.h"

#include <cstring>

#include "common/sync/mutex.h"

namespace spirl::envs {

StatusOr<SharedMjModel> CompileMjcf(const std::string& xml) {
  // MuJoCo's XML loader keeps parser state in globals; one load at a time.
  static Mutex load_mutex;
  constexpr const char* kFileName = "spirl_model.xml";
  auto vfs = std::make_unique<mjVFS>();  // ~2 MB: keep it off the stack
  mj_defaultVFS(vfs.get());
  if (mj_makeEmptyFileVFS(vfs.get(), kFileName, static_cast<int>(xml.size())) != 0) {
    return InternalError("cannot allocate MuJoCo VFS file");
  }
  const int index = mj_findFileVFS(vfs.get(), kFileName);
  std::memcpy(vfs->filedata[index], xml.data(), xml.size());
  char error[1024] = {0};
  mjModel* raw = nullptr;
  {
    MutexLock lock(&load_mutex);
    raw = mj_loadXML(kFileName, vfs.get(), error, sizeof(error));
  }
  mj_deleteVFS(vfs.get());
  if (raw == nullptr)
    return InvalidArgumentError(std::string("MuJoCo rejected the model: ") + error);
  return SharedMjModel(raw, [](const mjModel* m) { mj_deleteModel(const_cast<mjModel*>(m)); });
}

MjDataPtr MakeMjData(const mjModel* model) {
  mjData* data = mj_makeData(model);
  SPIRL_CHECK(data != nullptr, "mj_makeData failed");
  return MjDataPtr(data, &mj_deleteData);
}

}  // namespace spirl::envs
