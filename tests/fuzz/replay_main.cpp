// Replays a saved corpus through a fuzz target without libFuzzer (issue 36, item 6): linked
// with a target's LLVMFuzzerTestOneInput in the normal build, so that the ctests
// fuzz_corpus_<target> run every input the fuzzer kept (tests/fuzz/corpus/<target>/) through
// the reader on every build, with any compiler. An input that throws anything the target
// does not catch fails with its name; one that crashes names itself before the signal ends
// the process. No input at all fails too: a corpus that went missing must not pass.
//   <target>_replay FILE_OR_FOLDER...
#include <algorithm>
#include <csignal>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <unistd.h>
#include <vector>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

namespace fs = std::filesystem;

/// The input being replayed, for the signal handler: a fixed buffer, since the handler may
/// only call async-signal-safe functions (write, signal, raise).
char current_input[4096] = "";

extern "C" void name_the_crashing_input(int signal_number) {
  const char prefix[] = "replay: crashed on input ";
  (void)!write(STDERR_FILENO, prefix, sizeof prefix - 1);
  (void)!write(STDERR_FILENO, current_input, std::strlen(current_input));
  (void)!write(STDERR_FILENO, "\n", 1);
  std::signal(signal_number, SIG_DFL);
  std::raise(signal_number);
}

/// The files named, those of a folder in the order of their names (a stable order, so that
/// two runs replay the same sequence).
std::vector<fs::path> inputs_of(const std::vector<std::string>& arguments) {
  std::vector<fs::path> inputs;
  for (const std::string& argument : arguments) {
    if (fs::is_directory(argument)) {
      std::vector<fs::path> folder;
      for (const fs::directory_entry& entry : fs::directory_iterator(argument))
        if (entry.is_regular_file()) folder.push_back(entry.path());
      std::sort(folder.begin(), folder.end());
      inputs.insert(inputs.end(), folder.begin(), folder.end());
    } else if (fs::is_regular_file(argument)) {
      inputs.emplace_back(argument);
    } else {
      std::fprintf(stderr, "replay: %s is neither a file nor a folder\n", argument.c_str());
      std::exit(2);
    }
  }
  return inputs;
}

std::string bytes_of(const fs::path& path) {
  std::ifstream stream(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(stream), std::istreambuf_iterator<char>()};
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<fs::path> inputs = inputs_of({argv + 1, argv + argc});
  if (inputs.empty()) {
    std::fprintf(stderr, "replay: no input to replay\n");
    return 2;
  }
  for (int signal_number : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT})
    std::signal(signal_number, name_the_crashing_input);
  for (const fs::path& input : inputs) {
    const std::string name = input.string();
    std::snprintf(current_input, sizeof current_input, "%s", name.c_str());
    const std::string bytes = bytes_of(input);
    try {
      LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    } catch (const std::exception& error) {
      std::fprintf(stderr, "replay: input %s threw an exception the reader let through: %s\n", name.c_str(),
                   error.what());
      return 1;
    } catch (...) {
      std::fprintf(stderr, "replay: input %s threw something the reader let through\n", name.c_str());
      return 1;
    }
  }
  std::printf("replayed %zu inputs: none crashed or threw\n", inputs.size());
  return 0;
}
