#pragma once
// Outputs are written under a temporary sibling name and renamed into place
// on commit(), so a crash or an error never leaves a half-written file or
// series (ARCHITECTURE.md, conventions). Without commit() the staging path is
// removed on destruction.

#include <filesystem>

namespace mrnav {

class StagedPath {
 public:
  enum class Kind { kFile, kDirectory };

  // Creates the parent folder of `final_path` and, for kDirectory, the staging folder.
  StagedPath(std::filesystem::path final_path, Kind kind);
  ~StagedPath();
  StagedPath(const StagedPath&) = delete;
  StagedPath& operator=(const StagedPath&) = delete;

  // Where to write now.
  const std::filesystem::path& staging() const { return staging_; }
  const std::filesystem::path& final_path() const { return final_; }

  // Replaces whatever stood at final_path with the staged result.
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace mrnav
