// Anchor translation unit so spirl_learner is a library before its first module lands.
namespace spirl::learner {
const char* LibraryName() { return "spirl_learner"; }
}  // namespace spirl::learner
