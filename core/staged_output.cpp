#include "core/staged_output.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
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
// Removes ".NAME.partial-PID-N" siblings of `final_path` whose process is gone (a run killed
// with -9 cannot clean up after itself; the next run does). Those of live processes stay.
void remove_stale_staging(const fs::path& final_path) {
  const std::string prefix = "." + final_path.filename().string() + ".partial-";
  std::error_code ec;
  const fs::path parent = final_path.parent_path().empty() ? fs::path(".") : final_path.parent_path();
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string rest = name.substr(prefix.size());
    const auto dash = rest.find('-');
    if (dash == 0 || dash == std::string::npos || dash > 9 || rest.find_first_not_of("0123456789-") != std::string::npos) continue;
    const long pid = std::stol(rest.substr(0, dash));  // at most 9 digits: no overflow
    if (pid <= 0) continue;
    if (::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;  // alive, or not ours to judge
    std::error_code remove_ec;
    fs::remove_all(it->path(), remove_ec);  // best effort
  }
}

}  // namespace

StagedPath::StagedPath(fs::path final_path, Kind kind) : final_(std::move(final_path)) {
  if (final_.filename().empty()) final_ = final_.parent_path();
  std::error_code ec;
  if (!final_.parent_path().empty()) fs::create_directories(final_.parent_path(), ec);
  if (ec) throw Error(ErrorCode::kInvalidInput, final_.parent_path().string() + ": cannot create folder (" + ec.message() + ")");
  remove_stale_staging(final_);
  staging_ = staging_name(final_);
  if (kind == Kind::kDirectory) {
    // A false return without error means a stale folder of that name: never reuse it.
    if (!fs::create_directory(staging_, ec) || ec) throw Error(ErrorCode::kInvalidInput, staging_.string() + ": cannot create folder (" + ec.message() + ")");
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
  // An old folder output is moved aside first and deleted only once the new
  // one is in place, so a failure at any step leaves one complete version.
  fs::path backup;
  if (fs::is_directory(final_)) {
    backup = staging_name(final_);
    fs::rename(final_, backup, ec);
    if (ec) throw Error(ErrorCode::kInvalidInput, final_.string() + ": cannot move the old output aside (" + ec.message() + ")");
  }
  fs::rename(staging_, final_, ec);  // atomic for files, and for folders onto a free name
  if (ec) {
    std::error_code restore;
    if (!backup.empty()) fs::rename(backup, final_, restore);
    throw Error(ErrorCode::kInvalidInput, final_.string() + ": cannot move output into place (" + ec.message() + ")");
  }
  committed_ = true;
  if (!backup.empty()) fs::remove_all(backup, ec);  // best effort: the new output is complete
}

}  // namespace mrnav
