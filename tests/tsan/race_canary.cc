// A program with two real data races whose reading side runs inside the libstdc++ functions
// that the TSan stage's suppressions once named (std::string::compare, the stream buffer's
// xsputn). Built only with -DSPIRL_TSAN=ON; TsanSuppressionsKeepRealRacesTest runs it with
// tests/tsan.supp and passes only if TSan reports both races, so no suppression can hide
// races in the project's own string compares or stream writes. Compiled at -O0 so the reads
// go through libstdc++'s out-of-line functions as libzmq's did, not through inlined copies.
#include <cstdio>
#include <sstream>
#include <string>
#include <thread>

namespace {

std::string shared_text(64, 'a');  // written and read by two threads with no lock: the races

void WriteWithoutLock() {
  for (int i = 0; i < 2000; ++i) shared_text[i % 64] = static_cast<char>('a' + i % 2);
}

int CompareWithoutLock() {
  const std::string other(64, 'a');
  int differences = 0;
  for (int i = 0; i < 2000; ++i) differences += shared_text.compare(other) != 0;
  return differences;
}

size_t StreamWithoutLock() {
  size_t bytes = 0;
  for (int i = 0; i < 2000; ++i) {
    std::ostringstream out;
    out << shared_text;
    bytes += out.str().size();
  }
  return bytes;
}

}  // namespace

int main() {
  int differences = 0;
  std::thread compare_writer(WriteWithoutLock);
  std::thread comparer([&] { differences = CompareWithoutLock(); });
  compare_writer.join();
  comparer.join();
  size_t bytes = 0;
  std::thread stream_writer(WriteWithoutLock);
  std::thread streamer([&] { bytes = StreamWithoutLock(); });
  stream_writer.join();
  streamer.join();
  std::printf("race canary done (%d differences, %zu bytes)\n", differences, bytes);
  return 0;
}
