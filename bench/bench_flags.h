// Command-line flags of the bench programs: `--name value` pairs, each stored in a field of
// the program's Args.
#ifndef CALIB_BENCH_BENCH_FLAGS_H_
#define CALIB_BENCH_BENCH_FLAGS_H_

#include <cstddef>
#include <cstdio>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace calib::bench {

// A flag and the field of `Args` its value goes to (std::stoi / std::stoul for numbers).
template <typename Args>
struct Flag {
  const char* name;
  std::variant<int Args::*, std::size_t Args::*, std::string Args::*> field;
};

// Parses argv[1..argc) as `--name value` pairs of `flags` into `args`. With `rest`
// (nullptr: "--" is an unknown flag), the words after "--" go there. False, with a
// message on stderr, for a flag without a value or an unknown flag.
template <typename Args>
bool ParseFlags(int argc, char** argv, std::span<const Flag<Args>> flags, Args& args,
                std::vector<std::string>* rest = nullptr) {
  for (int i = 1; i < argc; ++i) {
    const std::string k = argv[i];
    if (rest != nullptr && k == "--") {
      rest->assign(argv + i + 1, argv + argc);
      return true;
    }
    if (i + 1 >= argc) {
      std::fprintf(stderr, "flag %s needs a value\n", k.c_str());
      return false;
    }
    const std::string v = argv[++i];
    const Flag<Args>* flag = nullptr;
    for (const Flag<Args>& f : flags) {
      if (k == f.name) flag = &f;
    }
    if (flag == nullptr) {
      std::fprintf(stderr, "unknown flag %s\n", k.c_str());
      return false;
    }
    if (const auto* n = std::get_if<int Args::*>(&flag->field)) {
      args.** n = std::stoi(v);
    } else if (const auto* u = std::get_if<std::size_t Args::*>(&flag->field)) {
      args.** u = std::stoul(v);
    } else {
      args.*std::get<std::string Args::*>(flag->field) = v;
    }
  }
  return true;
}

}  // namespace calib::bench

#endif  // CALIB_BENCH_BENCH_FLAGS_H_
