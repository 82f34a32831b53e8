#include "core/staged_output.hpp"

#include <unistd.h>

#include <atomic>
#include <string>
#include <system_error>

#include "core/error.hpp"

namespace mrnav {
namespace fs = std::filesystem;

namespace {
fs::path staging_name(const fs::path& final_path) {
  static std::atomic<unsigned> counter{0};
  return final_path.parent_path() / ("." + final_path.filename().string() + ".partial-" +
                                     std::to_string(::getpid()) + "-" + std::to_string(counter++));
}
}  // namespace

StagedPath::StagedPath(fs::path final_path, Kind kind) : final_(std::move(final_path)) {
  if (final_.filename().empty()) final_ = final_.parent_path();
  std::error_code ec;
  if (!final_.parent_path().empty()) fs::create_directories(final_.parent_path(), ec);
  if (ec) throw Error(ErrorCode::kInvalidInput, final_.parent_path().string() + ": cannot create folder (" + ec.message() + ")");
  staging_ = staging_name(final_);
  if (kind == Kind::kDirectory) {
    fs::create_directory(staging_, ec);
    if (ec) throw Error(ErrorCode::kInvalidInput, staging_.string() + ": cannot create folder (" + ec.message() + ")");
  }
}

StagedPath::~StagedPath() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);  // best effort: never throw from a destructor
}

void StagedPath::commit() {
  std::error_code ec;
  if (fs::is_directory(final_) && !fs::is_directory(staging_)) {
    throw Error(ErrorCode::kInvalidInput, final_.string() + ": is a folder, expected a file path");
  }
  if (fs::exists(final_) && fs::is_directory(final_)) fs::remove_all(final_, ec);
  fs::rename(staging_, final_, ec);
  if (ec) throw Error(ErrorCode::kInvalidInput, final_.string() + ": cannot move output into place (" + ec.message() + ")");
  committed_ = true;
}

}  // namespace mrnav
