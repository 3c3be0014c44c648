// Anchor translation unit so spirl_replay is a library before its first module lands.
namespace spirl::replay {
const char* LibraryName() { return "spirl_replay"; }
}  // namespace spirl::replay
