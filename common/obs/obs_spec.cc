#include "common/obs/obs_spec.h"

#include <algorithm>

namespace spirl {

void ObsSpec::Add(const std::string& name, int size) {
  SPIRL_CHECK(size > 0, "observation part '" + name + "' must have a positive size");
  SPIRL_CHECK(Find(name) == nullptr, "duplicate observation part '" + name + "'");
  parts.push_back({name, dim, size});
  dim += size;
}

const ObsPart* ObsSpec::Find(const std::string& name) const {
  auto it =
      std::find_if(parts.begin(), parts.end(), [&](const ObsPart& p) { return p.name == name; });
  return it == parts.end() ? nullptr : &*it;
}

std::string ObsSpec::ToString() const {
  std::string out;
  for (const ObsPart& part : parts) {
    if (!out.empty()) out += ",";
    out += part.name + ":" + std::to_string(part.size);
  }
  return out;
}

StatusOr<ObsSelector> ObsSelector::Create(const ObsSpec& spec,
                                          const std::vector<std::string>& names) {
  ObsSelector selector;
  if (names.empty()) {
    selector.source_parts_ = spec.parts;
  } else {
    for (const std::string& name : names) {
      const ObsPart* part = spec.Find(name);
      if (part == nullptr) {
        return NotFoundError("observation has no part '" + name + "' (it has " + spec.ToString() +
                             ")");
      }
      selector.source_parts_.push_back(*part);
    }
  }
  for (const ObsPart& part : selector.source_parts_) selector.spec_.Add(part.name, part.size);
  selector.dim_ = selector.spec_.dim;
  return selector;
}

void ObsSelector::Apply(std::span<const float> full, std::span<float> out) const {
  SPIRL_CHECK(out.size() >= static_cast<size_t>(dim_), "ObsSelector output too small");
  float* dst = out.data();
  for (const ObsPart& part : source_parts_) {
    SPIRL_CHECK(full.size() >= static_cast<size_t>(part.offset + part.size),
                "observation too small");
    std::copy_n(full.data() + part.offset, part.size, dst);
    dst += part.size;
  }
}

}  // namespace spirl
