#pragma once
// A fresh, empty-named temporary folder for one test (not created: the code under test makes it).
#include <unistd.h>

#include <filesystem>
#include <string>

inline std::filesystem::path scratch_dir(const std::string& prefix, const std::string& name) {
  auto d = std::filesystem::temp_directory_path() /
           ("stiffmap_" + prefix + "_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(d);
  return d;
}
