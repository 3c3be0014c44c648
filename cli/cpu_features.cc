#include "cli/cpu_features.h"

namespace spirl::cli {
namespace {

// SPIRL_ENABLED(M) is 1 when the macro M is defined as 1 (as the compiler defines its ISA
// macros) and 0 when it is not defined: M expands to 1, which pastes to the placeholder
// "0," and shifts a 1 into the second argument; an undefined M pastes to a junk token.
#define SPIRL_PLACEHOLDER_1 0,
#define SPIRL_ENABLED(macro) SPIRL_ENABLED_1(macro)
#define SPIRL_ENABLED_1(value) SPIRL_ENABLED_2(SPIRL_PLACEHOLDER_##value)
#define SPIRL_ENABLED_2(arg1_or_junk) SPIRL_ENABLED_3(arg1_or_junk 1, 0)
#define SPIRL_ENABLED_3(ignored, value, ...) value

#define SPIRL_BUILD_BIT(bit, name, macro) | (uint32_t{SPIRL_ENABLED(macro)} << (bit))

}  // namespace

const uint32_t kBuildCpuFeatures = 0 SPIRL_CPU_FEATURES(SPIRL_BUILD_BIT);

}  // namespace spirl::cli
