#pragma once
// "host, load L, YYYY-MM-DD": the machine, its 1-minute load and the date, for the first line a
// benchmark prints (figures quoted in the docs say where and when they were measured).

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>

namespace mrnav::bench {

inline std::string machine_line() {
  char host[256] = "?";
  gethostname(host, sizeof host);
  double load[3] = {0, 0, 0};
  getloadavg(load, 3);
  const std::time_t now = std::time(nullptr);
  char date[32];
  std::strftime(date, sizeof date, "%Y-%m-%d", std::gmtime(&now));
  char line[320];
  std::snprintf(line, sizeof line, "%s, load %.1f, %s", host, load[0], date);
  return line;
}

}  // namespace mrnav::bench
