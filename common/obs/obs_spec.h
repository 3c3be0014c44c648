#pragma once
// Observation layout: a flat float32 vector made of named parts ("position", "velocity",
// "walls", ...), shared by environments, dataset headers, the skill model and the learners. Configs
// pick the parts the prior, the policy and the critic see by name; ObsSelector gathers them into a
// smaller contiguous vector.

#include <span>
#include <string>
#include <vector>

#include "common/status.h"

namespace spirl {

// A named slice [offset, offset + size) of the observation vector.
struct ObsPart {
  std::string name;
  int offset = 0;
  int size = 0;

  bool operator==(const ObsPart&) const = default;
};

// The shape of an observation: total dimension and its parts, in order, without gaps.
struct ObsSpec {
  int dim = 0;
  std::vector<ObsPart> parts;

  // Appends a part after the existing ones.
  void Add(const std::string& name, int size);
  // The part with this name, or nullptr.
  const ObsPart* Find(const std::string& name) const;
  // Comma-separated part names with sizes, e.g. "position:2,velocity:2,walls:16".
  std::string ToString() const;
};

// Copies a chosen subset of parts, in the order asked for, out of full observations.
class ObsSelector {
 public:
  // Fails with kNotFound naming the part when `names` lists a part `spec` lacks. An empty
  // `names` selects every part.
  static StatusOr<ObsSelector> Create(const ObsSpec& spec, const std::vector<std::string>& names);

  int dim() const { return dim_; }
  // The spec of the selected vector (parts re-based to the new offsets).
  const ObsSpec& spec() const { return spec_; }
  // `full` has the source spec's dim floats; `out` receives dim() floats.
  void Apply(std::span<const float> full, std::span<float> out) const;

 private:
  std::vector<ObsPart> source_parts_;
  ObsSpec spec_;
  int dim_ = 0;
};

}  // namespace spirl
