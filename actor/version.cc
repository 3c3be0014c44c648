// Anchor translation unit so spirl_actor is a library before its first module lands.
namespace spirl::actor {
const char* LibraryName() { return "spirl_actor"; }
}  // namespace spirl::actor
