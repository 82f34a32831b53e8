#pragma once
// Inside the Pulseq reader: the file as sections of tokenised lines, and the
// parser that reads one section at a time into event tables and then the
// blocks. Only mri/pulseq_*.cpp include this.

#include <charconv>
#include <cmath>
#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/log.hpp"
#include "core/text.hpp"
#include "mri/pulseq_reader.hpp"

namespace mrnav::mri::detail {

struct Line {
  std::size_t number = 0;
  std::vector<std::string_view> tokens;
  std::string_view text;  // trimmed, comment removed
};

struct Section {
  std::string name;  // "[BLOCKS]" or "extension LABELSET 1"
  std::size_t line = 0;
  std::vector<Line> lines;
};

struct BlockRow {
  std::size_t line = 0;
  std::size_t duration_or_delay = 0;
  std::size_t rf = 0, g[3] = {0, 0, 0}, adc = 0, ext = 0;
};

// An "extension NAME ID" table: LABELSET/LABELINC rows are read, other extensions' events ignored.
struct ExtensionSpec {
  std::string name;
  std::map<std::size_t, Label> labels;
  bool known = false;
};
// A row of [EXTENSIONS]: the linked list a block points into.
struct ExtensionRow {
  std::size_t type = 0, ref = 0, next = 0, line = 0;
};

std::string_view trim(std::string_view s);
std::vector<std::string_view> split(std::string_view s);

class Parser {
 public:
  Parser(std::string_view text, std::string where, PulseqReadReport& report)
      : text_(text), where_(std::move(where)), report_(report) {}

  Sequence parse();

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw Error(ErrorCode::kInvalidInput, where_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail_file(const std::string& what) const { throw Error(ErrorCode::kInvalidInput, where_ + ": " + what); }
  void warn(const std::string& what) {
    report_.warnings.push_back(where_ + ": " + what);
    log::warning(where_, ": ", what);
  }

  double number(const Line& l, std::size_t i, const char* what) const {
    const std::string_view t = l.tokens[i];
    double v = 0.0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size() || !std::isfinite(v))
      fail(l.number, std::string(what) + " \"" + std::string(t) + "\" is not a number");
    return v;
  }
  long long integer(const Line& l, std::size_t i, const char* what) const {
    const std::string_view t = l.tokens[i];
    long long v = 0;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || end != t.data() + t.size())
      fail(l.number, std::string(what) + " \"" + std::string(t) + "\" is not an integer");
    return v;
  }
  std::size_t id(const Line& l, std::size_t i, const char* what) const {
    const long long v = integer(l, i, what);
    if (v < 0) fail(l.number, std::string(what) + " " + std::to_string(v) + " is negative");
    return static_cast<std::size_t>(v);
  }
  void expect_columns(const Line& l, std::initializer_list<std::size_t> counts, const std::string& what) const {
    for (std::size_t c : counts)
      if (l.tokens.size() == c) return;
    const std::string expected = join(counts, " or ", [](std::size_t c) { return std::to_string(c); });
    fail(l.number, what + " line has " + std::to_string(l.tokens.size()) + " fields, expected " + expected +
                       " for version " + version_text());
  }
  // A new id of an event table: 0 is "none", and no id twice.
  template <typename Table>
  void check_new_id(const Table& table, std::size_t key, const Line& l, const char* what) const {
    if (key == 0) fail(l.number, std::string(what) + " id 0 is reserved for \"none\"");
    if (table.count(key)) fail(l.number, std::string(what) + " id " + std::to_string(key) + " defined twice");
  }
  std::string version_text() const {
    return std::to_string(seq_.version_major) + "." + std::to_string(seq_.version_minor) + "." + std::to_string(seq_.version_revision);
  }
  long version() const { return seq_.version_major * 1000000L + seq_.version_minor * 1000L + seq_.version_revision; }
  bool legacy() const { return version() < 1004000; }  // [DELAYS] and implied block durations
  bool v15() const { return version() >= 1005000; }

  const std::vector<double>& shape(std::size_t shape_id, const Line& l, const char* what) const {
    const auto it = shapes_.find(shape_id);
    if (it == shapes_.end()) fail(l.number, std::string(what) + " shape " + std::to_string(shape_id) + " is not in [SHAPES]");
    return it->second;
  }
  // The sample times of an RF or arbitrary gradient of `samples` samples: raster centres (time_id 0)
  // or its time shape in raster units.
  struct SampleTimes {
    std::vector<double> t_s;
    double shape_duration_s = 0.0;
    bool time_shaped = false;
  };
  SampleTimes sample_times(long long time_id, std::size_t samples, double raster_s, const Line& l, const char* event,
                           const char* samples_name) const;

  // pulseq_reader.cpp: the sections, the header ones.
  void split_sections();
  void check_signature();
  void read_version(const Section& s);
  void index_sections();
  const Section* section(const char* name) const;
  void read_definitions(const Section& s);
  void read_shapes(const Section& s);
  // pulseq_events.cpp: the event tables.
  void read_rf(const Section& s);
  void read_gradients(const Section& s);
  void read_trapezoids(const Section& s);
  void read_adcs(const Section& s);
  void read_delays(const Section& s);
  void read_extension_specs();
  void read_extension_lists(const Section& s);
  std::vector<Label> labels_of(std::size_t ext, const BlockRow& row) const;
  // pulseq_blocks.cpp: the blocks from the tables.
  void build();
  std::vector<BlockRow> read_block_rows(const Section& s) const;
  Block assemble_block(const BlockRow& r) const;
  void restore_first_last(Block& b, const BlockRow& r, double last_value_Hz_per_m[3]) const;
  void check_total_duration();

  std::string_view text_;
  std::string where_;
  PulseqReadReport& report_;
  Sequence seq_;
  std::vector<Section> sections_;
  std::size_t signature_offset_ = std::string_view::npos;  // of "[SIGNATURE]" in text_
  bool has_version_ = false;
  std::map<std::string, const Section*> by_name_;  // the [NAME] sections
  std::vector<const Section*> extension_sections_;
  std::map<std::size_t, std::vector<double>> shapes_;
  // Event tables, each row remembered with its line for later messages.
  std::map<std::size_t, std::pair<RfPulse, std::size_t>> rfs_;
  std::map<std::size_t, std::pair<Gradient, std::size_t>> grads_;
  std::map<std::size_t, bool> grad_has_first_last_;
  std::map<std::size_t, std::pair<Adc, std::size_t>> adcs_;
  std::map<std::size_t, double> delays_s_;
  std::map<std::size_t, ExtensionSpec> extension_specs_;  // by extension type id
  std::map<std::size_t, ExtensionRow> extension_rows_;
};

}  // namespace mrnav::mri::detail
