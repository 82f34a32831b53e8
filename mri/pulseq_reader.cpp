#include "mri/pulseq_reader.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "core/constants.hpp"
#include "core/error.hpp"
#include "core/log.hpp"
#include "mri/md5.hpp"

namespace mrnav::mri {

std::vector<double> decompress_shape(const std::vector<double>& packed, std::size_t num_samples) {
  std::vector<double> out;
  out.reserve(num_samples);
  std::size_t i = 0;
  while (i < packed.size()) {
    const double v = packed[i];
    if (i + 1 < packed.size() && packed[i + 1] == v) {
      if (i + 2 >= packed.size())
        throw std::invalid_argument("a repeated value at the end of the data lacks its run count");
      const double count = packed[i + 2];
      if (!(count >= 0.0) || count != std::floor(count))
        throw std::invalid_argument("run count " + std::to_string(count) + " is not a non-negative integer");
      if (out.size() + count + 2.0 > static_cast<double>(num_samples))
        throw std::invalid_argument("the runs give more than num_samples " + std::to_string(num_samples) + " samples");
      out.insert(out.end(), static_cast<std::size_t>(count) + 2, v);
      i += 3;
    } else {
      out.push_back(v);
      ++i;
    }
    if (out.size() > num_samples)
      throw std::invalid_argument("the data gives more than num_samples " + std::to_string(num_samples) + " samples");
  }
  if (out.size() != num_samples)
    throw std::invalid_argument("the data gives " + std::to_string(out.size()) + " samples, num_samples says " +
                                std::to_string(num_samples));
  double sum = 0.0;
  for (double& x : out) {
    sum += x;
    x = sum;
  }
  return out;
}

std::vector<double> compress_shape(const std::vector<double>& samples) {
  // Differences quantised to 1e-7 of the unit (as the Pulseq toolboxes do) so that runs of equal
  // steps are recognised despite rounding; the quantisation error does not accumulate because the
  // steps are taken between quantised cumulative values.
  constexpr double kQuantum = 1e-7;
  std::vector<double> steps;
  steps.reserve(samples.size());
  double previous = 0.0;
  for (double s : samples) {
    const double q = std::round(s / kQuantum);
    steps.push_back(q - previous);
    previous = q;
  }
  std::vector<double> packed;
  for (std::size_t i = 0; i < steps.size();) {
    std::size_t j = i + 1;
    while (j < steps.size() && steps[j] == steps[i]) ++j;
    const std::size_t run = j - i;
    packed.push_back(steps[i] * kQuantum);
    if (run >= 2) {
      packed.push_back(steps[i] * kQuantum);
      packed.push_back(static_cast<double>(run - 2));
    }
    i = j;
  }
  return packed;
}

namespace {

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

class Parser {
 public:
  Parser(std::string_view text, std::string where, PulseqReadReport& report)
      : text_(text), where_(std::move(where)), report_(report) {}

  Sequence parse();

 private:
  [[noreturn]] void fail(std::size_t line, const std::string& what) const {
    throw Error(ErrorCode::kInvalidInput, where_ + ":" + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void fail_file(const std::string& what) const {
    throw Error(ErrorCode::kInvalidInput, where_ + ": " + what);
  }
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
    std::string expected;
    for (std::size_t c : counts) expected += (expected.empty() ? "" : " or ") + std::to_string(c);
    fail(l.number, what + " line has " + std::to_string(l.tokens.size()) + " fields, expected " + expected +
                       " for version " + version_text());
  }
  std::string version_text() const {
    return std::to_string(seq_.version_major) + "." + std::to_string(seq_.version_minor) + "." +
           std::to_string(seq_.version_revision);
  }
  long version() const { return seq_.version_major * 1000000L + seq_.version_minor * 1000L + seq_.version_revision; }

  void split_sections();
  void check_signature();
  void read_version(const Section& s);
  void read_definitions(const Section& s);
  void read_shapes(const Section& s);
  void build();

  const std::vector<double>& shape(std::size_t shape_id, const Line& l, const char* what) const {
    const auto it = shapes_.find(shape_id);
    if (it == shapes_.end())
      fail(l.number, std::string(what) + " shape " + std::to_string(shape_id) + " is not in [SHAPES]");
    return it->second;
  }

  std::string_view text_;
  std::string where_;
  PulseqReadReport& report_;
  Sequence seq_;
  std::vector<Section> sections_;
  std::map<std::size_t, std::vector<double>> shapes_;
  std::size_t signature_offset_ = std::string_view::npos;  // of "[SIGNATURE]" in text_
  bool has_version_ = false;
};

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string_view::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

std::vector<std::string_view> split(std::string_view s) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (i < s.size()) {
    while (i < s.size() && (s[i] == ' ' || s[i] == '\t' || s[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < s.size() && s[i] != ' ' && s[i] != '\t' && s[i] != '\r') ++i;
    if (i > start) out.push_back(s.substr(start, i - start));
  }
  return out;
}

void Parser::split_sections() {
  std::size_t pos = 0, number = 0;
  while (pos < text_.size()) {
    std::size_t end = text_.find('\n', pos);
    if (end == std::string_view::npos) end = text_.size();
    ++number;
    std::string_view raw = text_.substr(pos, end - pos);
    const std::size_t line_start = pos;
    pos = end + 1;
    if (const auto hash = raw.find('#'); hash != std::string_view::npos) raw = raw.substr(0, hash);
    const std::string_view t = trim(raw);
    if (t.empty()) continue;
    if (t.front() == '[' || t.rfind("extension ", 0) == 0) {
      if (t.front() == '[' && t.back() != ']') fail(number, "section header \"" + std::string(t) + "\" lacks its ']'");
      sections_.push_back({std::string(t), number, {}});
      if (t == "[SIGNATURE]") signature_offset_ = line_start + raw.find('[');
      continue;
    }
    if (sections_.empty()) fail(number, "\"" + std::string(t) + "\" before any [SECTION]");
    sections_.back().lines.push_back({number, split(t), t});
  }
}

void Parser::check_signature() {
  const Section* sig = nullptr;
  for (const Section& s : sections_)
    if (s.name == "[SIGNATURE]") sig = &s;
  if (!sig) return;
  report_.has_signature = true;
  std::string type, hash;
  for (const Line& l : sig->lines) {
    if (l.tokens.size() != 2) fail(l.number, "[SIGNATURE] line needs a key and a value");
    if (l.tokens[0] == "Type") type = std::string(l.tokens[1]);
    else if (l.tokens[0] == "Hash") hash = std::string(l.tokens[1]);
  }
  if (type != "md5") {
    warn("signature type \"" + type + "\" is not md5: not checked");
    return;
  }
  if (hash.empty()) fail(sig->line, "[SIGNATURE] has no Hash");
  std::transform(hash.begin(), hash.end(), hash.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  std::size_t end = signature_offset_;
  // The newline before [SIGNATURE] belongs to the signature section (not hashed).
  std::size_t trimmed = end;
  if (trimmed > 0 && text_[trimmed - 1] == '\n') --trimmed;
  if (trimmed > 0 && text_[trimmed - 1] == '\r') --trimmed;
  if (md5_hex(text_.substr(0, trimmed)) == hash) {
    report_.signature_matches = true;
  } else if (md5_hex(text_.substr(0, end)) == hash) {
    report_.signature_matches = true;
    report_.signature_needed_newline = true;
  } else {
    warn("md5 signature does not match the content (file edited after it was written?); read anyway");
  }
}

void Parser::read_version(const Section& s) {
  int major = -1, minor = -1, revision = -1;
  for (const Line& l : s.lines) {
    if (l.tokens.size() != 2) fail(l.number, "[VERSION] line needs a key and a value");
    // The revision may carry a suffix ("1.post1" in some pypulseq builds): its leading digits count.
    const std::string_view v = l.tokens[1];
    int value = 0;
    const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), value);
    if (ec != std::errc() || (end != v.data() + v.size() && l.tokens[0] != "revision"))
      fail(l.number, "version " + std::string(l.tokens[0]) + " \"" + std::string(v) + "\" is not an integer");
    if (l.tokens[0] == "major") major = value;
    else if (l.tokens[0] == "minor") minor = value;
    else if (l.tokens[0] == "revision") revision = value;
    else fail(l.number, "unknown [VERSION] key \"" + std::string(l.tokens[0]) + "\"");
  }
  if (major < 0 || minor < 0 || revision < 0) fail(s.line, "[VERSION] needs major, minor and revision");
  seq_.version_major = major;
  seq_.version_minor = minor;
  seq_.version_revision = revision;
  if (version() < 1002000 || version() >= 1006000)
    fail(s.line, "Pulseq version " + version_text() + " is not supported (1.2.0 to 1.5.x are)");
  has_version_ = true;
}

void Parser::read_definitions(const Section& s) {
  for (const Line& l : s.lines) {
    const std::string key(l.tokens[0]);
    const std::string value(trim(l.text.substr(l.tokens[0].size())));
    seq_.definitions[key] = value;
    auto raster = [&](double& target) {
      if (l.tokens.size() != 2) fail(l.number, key + " needs one value");
      target = number(l, 1, key.c_str());
      if (!(target > 0.0)) fail(l.number, key + " must be positive");
    };
    if (key == "GradientRasterTime") raster(seq_.raster.gradient_s);
    else if (key == "RadiofrequencyRasterTime") raster(seq_.raster.rf_s);
    else if (key == "AdcRasterTime") raster(seq_.raster.adc_s);
    else if (key == "BlockDurationRaster") raster(seq_.raster.block_s);
  }
}

void Parser::read_shapes(const Section& s) {
  // Pulseq before 1.4 always stored compressed shapes, even when as long as the samples.
  const bool always_compressed = version() < 1004000;
  std::size_t i = 0;
  const auto& lines = s.lines;
  while (i < lines.size()) {
    const Line& head = lines[i];
    if (head.tokens.size() != 2 || head.tokens[0] != "shape_id") fail(head.number, "expected \"shape_id N\"");
    const std::size_t shape_id = id(head, 1, "shape_id");
    if (shapes_.count(shape_id)) fail(head.number, "shape " + std::to_string(shape_id) + " defined twice");
    if (i + 1 >= lines.size() || lines[i + 1].tokens.size() != 2 || lines[i + 1].tokens[0] != "num_samples")
      fail(head.number, "shape " + std::to_string(shape_id) + ": expected \"num_samples N\" on the next line");
    const std::size_t num_samples = id(lines[i + 1], 1, "num_samples");
    if (num_samples == 0 || num_samples > 100000000)
      fail(lines[i + 1].number, "num_samples " + std::to_string(num_samples) + " is out of range");
    i += 2;
    std::vector<double> packed;
    while (i < lines.size() && !(lines[i].tokens.size() >= 1 && lines[i].tokens[0] == "shape_id")) {
      if (lines[i].tokens.size() != 1) fail(lines[i].number, "shape sample lines hold one number");
      packed.push_back(number(lines[i], 0, "shape sample"));
      ++i;
    }
    if (!always_compressed && packed.size() == num_samples) {
      shapes_[shape_id] = std::move(packed);
      continue;
    }
    try {
      shapes_[shape_id] = decompress_shape(packed, num_samples);
    } catch (const std::invalid_argument& e) {
      fail(head.number, "shape " + std::to_string(shape_id) + ": " + e.what() + " (truncated file?)");
    }
  }
}

double rf_center_from_shape(const RfPulse& rf) {
  // As the Pulseq toolboxes do: the middle of the samples within 1e-5 of the peak magnitude.
  double peak = 0.0;
  for (double m : rf.magnitude) peak = std::max(peak, std::abs(m));
  std::size_t first = 0, last = 0;
  bool found = false;
  for (std::size_t i = 0; i < rf.magnitude.size(); ++i)
    if (std::abs(rf.magnitude[i]) >= peak * 0.99999) {
      if (!found) first = i;
      last = i;
      found = true;
    }
  return found ? 0.5 * (rf.t_s[first] + rf.t_s[last]) : 0.0;
}

struct BlockRow {
  std::size_t line = 0;
  std::size_t duration_or_delay = 0;
  std::size_t rf = 0, g[3] = {0, 0, 0}, adc = 0, ext = 0;
};

void Parser::build() {
  const long v = version();
  const bool legacy = v < 1004000;  // [DELAYS] and implied block durations
  const bool v15 = v >= 1005000;

  std::map<std::string, const Section*> by_name;
  std::vector<const Section*> extension_sections;
  for (const Section& s : sections_) {
    if (s.name.rfind("extension ", 0) == 0) {
      extension_sections.push_back(&s);
      continue;
    }
    if (by_name.count(s.name)) fail(s.line, "section " + s.name + " appears twice");
    by_name[s.name] = &s;
  }
  auto section = [&](const char* name) -> const Section* {
    const auto it = by_name.find(name);
    return it == by_name.end() ? nullptr : it->second;
  };
  static const char* kKnown[] = {"[VERSION]", "[DEFINITIONS]", "[BLOCKS]", "[RF]", "[GRADIENTS]", "[TRAP]",
                                 "[ADC]", "[DELAYS]", "[EXTENSIONS]", "[SHAPES]", "[SIGNATURE]"};
  for (const auto& [name, s] : by_name)
    if (std::find(std::begin(kKnown), std::end(kKnown), name) == std::end(kKnown))
      warn("line " + std::to_string(s->line) + ": unknown section " + name + " skipped");

  if (const Section* s = section("[DEFINITIONS]")) read_definitions(*s);
  if (const Section* s = section("[SHAPES]")) read_shapes(*s);

  // Event tables, each row remembered with its line for later messages.
  std::map<std::size_t, std::pair<RfPulse, std::size_t>> rfs;
  std::map<std::size_t, std::pair<Gradient, std::size_t>> grads;
  std::map<std::size_t, bool> grad_has_first_last;
  std::map<std::size_t, std::pair<Adc, std::size_t>> adcs;
  std::map<std::size_t, double> delays_s;

  auto insert_id = [&](auto& table, std::size_t key, const Line& l, const char* what) {
    if (key == 0) fail(l.number, std::string(what) + " id 0 is reserved for \"none\"");
    if (table.count(key)) fail(l.number, std::string(what) + " id " + std::to_string(key) + " defined twice");
  };

  if (const Section* s = section("[RF]")) {
    for (const Line& l : s->lines) {
      const std::size_t cols = legacy ? 7 : v15 ? 12 : 8;
      expect_columns(l, {cols}, "[RF]");
      const std::size_t key = id(l, 0, "RF id");
      insert_id(rfs, key, l, "RF");
      RfPulse rf;
      std::size_t c = 1;
      rf.amplitude_Hz = number(l, c++, "RF amplitude");
      const std::size_t mag_id = id(l, c++, "RF magnitude shape id");
      const std::size_t phase_id = id(l, c++, "RF phase shape id");
      long long time_id = legacy ? 0 : integer(l, c++, "RF time shape id");
      if (v15) {
        rf.center_s = number(l, c++, "RF center") * 1e-6;
      }
      rf.delay_s = number(l, c++, "RF delay") * 1e-6;
      if (v15) {
        rf.freq_ppm = number(l, c++, "RF freq_ppm");
        rf.phase_ppm = number(l, c++, "RF phase_ppm");
      }
      rf.freq_offset_Hz = number(l, c++, "RF frequency offset");
      rf.phase_offset_rad = number(l, c++, "RF phase offset");
      if (v15) {
        const std::string_view use = l.tokens[c++];
        if (use.size() != 1 || std::string_view("erispu").find(use[0]) == std::string_view::npos)
          fail(l.number, "RF use \"" + std::string(use) + "\" is not one of e r i s p u");
        rf.use = use[0];
      }
      if (rf.delay_s < 0.0) fail(l.number, "RF delay is negative");
      rf.magnitude = shape(mag_id, l, "RF magnitude");
      if (phase_id == 0) fail(l.number, "RF phase shape id 0: a phase shape is required");
      const std::vector<double>& phase = shape(phase_id, l, "RF phase");
      if (phase.size() != rf.magnitude.size())
        fail(l.number, "RF phase shape has " + std::to_string(phase.size()) + " samples, magnitude shape " +
                           std::to_string(rf.magnitude.size()));
      rf.phase_rad.resize(phase.size());
      for (std::size_t i = 0; i < phase.size(); ++i) rf.phase_rad[i] = 2.0 * kPi * phase[i];
      rf.raster_s = seq_.raster.rf_s;
      if (time_id < 0) fail(l.number, "RF time shape id " + std::to_string(time_id) + " (oversampled timing) is not supported");
      if (time_id == 0) {
        rf.t_s.resize(rf.magnitude.size());
        for (std::size_t i = 0; i < rf.t_s.size(); ++i) rf.t_s[i] = (static_cast<double>(i) + 0.5) * rf.raster_s;
        rf.shape_duration_s = static_cast<double>(rf.magnitude.size()) * rf.raster_s;
      } else {
        const std::vector<double>& t = shape(static_cast<std::size_t>(time_id), l, "RF time");
        if (t.size() != rf.magnitude.size())
          fail(l.number, "RF time shape has " + std::to_string(t.size()) + " samples, magnitude shape " +
                             std::to_string(rf.magnitude.size()));
        for (std::size_t i = 1; i < t.size(); ++i)
          if (t[i] < t[i - 1]) fail(l.number, "RF time shape " + std::to_string(time_id) + " is not increasing");
        rf.t_s.resize(t.size());
        for (std::size_t i = 0; i < t.size(); ++i) rf.t_s[i] = t[i] * rf.raster_s;
        rf.shape_duration_s = rf.t_s.back();
        rf.time_shaped = true;
      }
      if (rf.center_s < 0.0) rf.center_s = rf_center_from_shape(rf);
      rfs[key] = {std::move(rf), l.number};
    }
  }

  if (const Section* s = section("[GRADIENTS]")) {
    for (const Line& l : s->lines) {
      const std::size_t cols = legacy ? 4 : v15 ? 7 : 5;
      expect_columns(l, {cols}, "[GRADIENTS]");
      const std::size_t key = id(l, 0, "gradient id");
      insert_id(grads, key, l, "gradient");
      Gradient g;
      g.kind = Gradient::Kind::kArbitrary;
      std::size_t c = 1;
      g.amplitude_Hz_per_m = number(l, c++, "gradient amplitude");
      double first_Hz = 0.0, last_Hz = 0.0;
      if (v15) {
        first_Hz = number(l, c++, "gradient first");
        last_Hz = number(l, c++, "gradient last");
      }
      const std::size_t shape_id = id(l, c++, "gradient shape id");
      const long long time_id = legacy ? 0 : integer(l, c++, "gradient time shape id");
      g.delay_s = number(l, c++, "gradient delay") * 1e-6;
      if (g.delay_s < 0.0) fail(l.number, "gradient delay is negative");
      g.waveform = shape(shape_id, l, "gradient");
      g.raster_s = seq_.raster.gradient_s;
      if (time_id < 0) fail(l.number, "gradient time shape id " + std::to_string(time_id) + " (oversampled timing) is not supported");
      if (time_id == 0) {
        g.t_s.resize(g.waveform.size());
        for (std::size_t i = 0; i < g.t_s.size(); ++i) g.t_s[i] = (static_cast<double>(i) + 0.5) * g.raster_s;
        g.shape_duration_s = static_cast<double>(g.waveform.size()) * g.raster_s;
      } else {
        const std::vector<double>& t = shape(static_cast<std::size_t>(time_id), l, "gradient time");
        if (t.size() != g.waveform.size())
          fail(l.number, "gradient time shape has " + std::to_string(t.size()) + " samples, amplitude shape " +
                             std::to_string(g.waveform.size()));
        for (std::size_t i = 1; i < t.size(); ++i)
          if (t[i] < t[i - 1]) fail(l.number, "gradient time shape " + std::to_string(time_id) + " is not increasing");
        g.t_s.resize(t.size());
        for (std::size_t i = 0; i < t.size(); ++i) g.t_s[i] = t[i] * g.raster_s;
        g.shape_duration_s = g.t_s.back();
        g.time_shaped = true;
      }
      if (v15) {
        const double a = g.amplitude_Hz_per_m;
        g.first = a != 0.0 ? first_Hz / a : 0.0;
        g.last = a != 0.0 ? last_Hz / a : 0.0;
      }
      grad_has_first_last[key] = v15;
      grads[key] = {std::move(g), l.number};
    }
  }

  if (const Section* s = section("[TRAP]")) {
    for (const Line& l : s->lines) {
      expect_columns(l, {6}, "[TRAP]");
      const std::size_t key = id(l, 0, "trapezoid id");
      insert_id(grads, key, l, "gradient");
      Gradient g;
      g.kind = Gradient::Kind::kTrapezoid;
      g.amplitude_Hz_per_m = number(l, 1, "trapezoid amplitude");
      g.rise_s = number(l, 2, "trapezoid rise") * 1e-6;
      g.flat_s = number(l, 3, "trapezoid flat") * 1e-6;
      g.fall_s = number(l, 4, "trapezoid fall") * 1e-6;
      g.delay_s = number(l, 5, "trapezoid delay") * 1e-6;
      g.raster_s = seq_.raster.gradient_s;
      if (g.rise_s < 0.0 || g.flat_s < 0.0 || g.fall_s < 0.0 || g.delay_s < 0.0)
        fail(l.number, "trapezoid times must not be negative");
      grads[key] = {std::move(g), l.number};
    }
  }

  if (const Section* s = section("[ADC]")) {
    for (const Line& l : s->lines) {
      expect_columns(l, {v15 ? std::size_t{9} : std::size_t{6}}, "[ADC]");
      const std::size_t key = id(l, 0, "ADC id");
      insert_id(adcs, key, l, "ADC");
      Adc a;
      std::size_t c = 1;
      const long long n = integer(l, c++, "ADC sample count");
      if (n <= 0) fail(l.number, "ADC sample count must be positive");
      a.num_samples = static_cast<std::size_t>(n);
      a.dwell_s = number(l, c++, "ADC dwell") * 1e-9;
      a.delay_s = number(l, c++, "ADC delay") * 1e-6;
      if (v15) {
        a.freq_ppm = number(l, c++, "ADC freq_ppm");
        a.phase_ppm = number(l, c++, "ADC phase_ppm");
      }
      a.freq_offset_Hz = number(l, c++, "ADC frequency offset");
      a.phase_offset_rad = number(l, c++, "ADC phase offset");
      if (v15 && id(l, c, "ADC phase shape id") != 0)
        warn("line " + std::to_string(l.number) + ": ADC phase modulation shape ignored");
      if (!(a.dwell_s > 0.0)) fail(l.number, "ADC dwell must be positive");
      if (a.delay_s < 0.0) fail(l.number, "ADC delay is negative");
      adcs[key] = {a, l.number};
    }
  }

  if (const Section* s = section("[DELAYS]")) {
    if (!legacy) fail(s->line, "[DELAYS] is a Pulseq 1.3 (and older) section; version " + version_text() + " must not have it");
    for (const Line& l : s->lines) {
      expect_columns(l, {2}, "[DELAYS]");
      const std::size_t key = id(l, 0, "delay id");
      insert_id(delays_s, key, l, "delay");
      const double d = number(l, 1, "delay") * 1e-6;
      if (d < 0.0) fail(l.number, "delay is negative");
      delays_s[key] = d;
    }
  }

  // Extensions: named specification tables and the linked lists blocks point into.
  struct ExtSpec {
    std::string name;
    std::map<std::size_t, Label> labels;  // LABELSET/LABELINC rows
    bool known = false;
  };
  std::map<std::size_t, ExtSpec> ext_specs;  // by extension type id
  for (const Section* s : extension_sections) {
    const std::vector<std::string_view> head = split(s->name);
    if (head.size() != 3) fail(s->line, "expected \"extension NAME ID\"");
    const Line head_line{s->line, head, s->name};
    const std::size_t type = id(head_line, 2, "extension id");
    if (ext_specs.count(type)) fail(s->line, "extension id " + std::to_string(type) + " declared twice");
    ExtSpec spec;
    spec.name = std::string(head[1]);
    if (spec.name == "LABELSET" || spec.name == "LABELINC") {
      spec.known = true;
      for (const Line& l : s->lines) {
        expect_columns(l, {3}, spec.name);
        const std::size_t key = id(l, 0, "label id");
        if (spec.labels.count(key)) fail(l.number, spec.name + " id " + std::to_string(key) + " defined twice");
        Label label;
        label.op = spec.name == "LABELSET" ? Label::Op::kSet : Label::Op::kInc;
        label.value = static_cast<int>(integer(l, 1, "label value"));
        label.name = std::string(l.tokens[2]);
        for (char ch : label.name)
          if (!std::isupper(static_cast<unsigned char>(ch)) && !std::isdigit(static_cast<unsigned char>(ch)) && ch != '_')
            fail(l.number, "label name \"" + label.name + "\" is not an upper-case identifier");
        spec.labels[key] = label;
      }
    } else {
      warn("line " + std::to_string(s->line) + ": extension " + spec.name + " is not supported; its events are ignored");
    }
    ext_specs[type] = std::move(spec);
  }
  struct ExtRow {
    std::size_t type = 0, ref = 0, next = 0, line = 0;
  };
  std::map<std::size_t, ExtRow> ext_rows;
  if (const Section* s = section("[EXTENSIONS]")) {
    for (const Line& l : s->lines) {
      expect_columns(l, {4}, "[EXTENSIONS]");
      const std::size_t key = id(l, 0, "extension list id");
      insert_id(ext_rows, key, l, "extension list");
      ext_rows[key] = {id(l, 1, "extension type"), id(l, 2, "extension ref"), id(l, 3, "extension next id"), l.number};
    }
  }
  auto labels_of = [&](std::size_t ext, const BlockRow& row) {
    std::vector<Label> labels;
    std::size_t steps = 0;
    while (ext != 0) {
      const auto it = ext_rows.find(ext);
      if (it == ext_rows.end())
        fail(row.line, "extension list " + std::to_string(ext) + " is not in [EXTENSIONS]");
      if (++steps > ext_rows.size()) fail(it->second.line, "extension list " + std::to_string(ext) + " loops");
      const ExtRow& e = it->second;
      const auto spec = ext_specs.find(e.type);
      if (spec == ext_specs.end())
        fail(e.line, "extension type " + std::to_string(e.type) + " has no \"extension NAME " + std::to_string(e.type) + "\" table");
      if (spec->second.known) {
        const auto label = spec->second.labels.find(e.ref);
        if (label == spec->second.labels.end())
          fail(e.line, spec->second.name + " " + std::to_string(e.ref) + " is not defined");
        labels.push_back(label->second);
      }
      ext = e.next;
    }
    // The list is stored last-added-first; keep the order in which they were added.
    std::reverse(labels.begin(), labels.end());
    return labels;
  };

  const Section* blocks = section("[BLOCKS]");
  if (!blocks) fail_file("no [BLOCKS] section");
  std::vector<BlockRow> rows;
  std::size_t expected_num = 1;
  for (const Line& l : blocks->lines) {
    if (legacy) expect_columns(l, {7, 8}, "[BLOCKS]");
    else expect_columns(l, {8}, "[BLOCKS]");
    BlockRow r;
    r.line = l.number;
    if (id(l, 0, "block number") != expected_num)
      fail(l.number, "block number " + std::string(l.tokens[0]) + ", expected " + std::to_string(expected_num));
    ++expected_num;
    r.duration_or_delay = id(l, 1, legacy ? "delay id" : "block duration");
    r.rf = id(l, 2, "RF id");
    for (int a = 0; a < 3; ++a) r.g[a] = id(l, 3 + a, "gradient id");
    r.adc = id(l, 6, "ADC id");
    r.ext = l.tokens.size() > 7 ? id(l, 7, "extension id") : 0;
    rows.push_back(r);
  }

  constexpr double kTimeTolerance_s = 1e-9;  // far below every raster (100 ns ADC raster)
  double last_value[3] = {0.0, 0.0, 0.0};     // v1.2-1.4 first/last bookkeeping, in Hz/m
  seq_.blocks.reserve(rows.size());
  for (const BlockRow& r : rows) {
    Block b;
    const std::string name = "block " + std::to_string(seq_.blocks.size() + 1);
    if (r.rf) {
      const auto it = rfs.find(r.rf);
      if (it == rfs.end()) fail(r.line, name + " references RF " + std::to_string(r.rf) + ", which [RF] does not define");
      b.rf = it->second.first;
    }
    for (int a = 0; a < 3; ++a) {
      if (!r.g[a]) continue;
      const auto it = grads.find(r.g[a]);
      if (it == grads.end())
        fail(r.line, name + " references gradient " + std::to_string(r.g[a]) + ", which neither [TRAP] nor [GRADIENTS] defines");
      b.gradient(a) = it->second.first;
    }
    if (r.adc) {
      const auto it = adcs.find(r.adc);
      if (it == adcs.end()) fail(r.line, name + " references ADC " + std::to_string(r.adc) + ", which [ADC] does not define");
      b.adc = it->second.first;
    }
    b.labels = labels_of(r.ext, r);

    double longest = 0.0;
    if (b.rf) longest = std::max(longest, b.rf->duration_s());
    if (b.adc) longest = std::max(longest, b.adc->duration_s());
    for (int a = 0; a < 3; ++a)
      if (b.gradient(a)) longest = std::max(longest, b.gradient(a)->duration_s());
    if (legacy) {
      double delay = 0.0;
      if (r.duration_or_delay) {
        const auto it = delays_s.find(r.duration_or_delay);
        if (it == delays_s.end())
          fail(r.line, name + " references delay " + std::to_string(r.duration_or_delay) + ", which [DELAYS] does not define");
        delay = it->second;
      }
      b.duration_s = std::max(delay, longest);
    } else {
      b.duration_s = static_cast<double>(r.duration_or_delay) * seq_.raster.block_s;
      if (longest > b.duration_s + kTimeTolerance_s)
        fail(r.line, name + " lasts " + std::to_string(b.duration_s * 1e6) + " us but holds an event of " +
                         std::to_string(longest * 1e6) + " us");
    }

    // First/last of arbitrary gradients before v1.5 (Pulseq MATLAB/pypulseq readers): first is the
    // value the same axis ended on in the previous block when that gradient ran to its block's end
    // (else 0); last is the end value, from the time shape, or restored from the raster-centre samples
    // by alternating extrapolation e[k+1] = 2 w[k] - e[k] starting at first.
    for (int a = 0; a < 3; ++a) {
      std::optional<Gradient>& g = b.gradient(a);
      if (!g || g->kind != Gradient::Kind::kArbitrary) {
        last_value[a] = 0.0;
        continue;
      }
      const double amp = g->amplitude_Hz_per_m;
      if (!grad_has_first_last[r.g[a]]) {
        if (g->delay_s > 0.0) last_value[a] = 0.0;
        const double first_Hz = last_value[a];
        double last_Hz = 0.0;
        if (g->time_shaped) {
          last_Hz = amp * g->waveform.back();
        } else {
          double edge = first_Hz;
          for (double w : g->waveform) edge = 2.0 * amp * w - edge;
          last_Hz = edge;
        }
        g->first = amp != 0.0 ? first_Hz / amp : 0.0;
        g->last = amp != 0.0 ? last_Hz / amp : 0.0;
      }
      last_value[a] = g->duration_s() + kTimeTolerance_s < b.duration_s ? 0.0 : amp * g->last;
    }
    seq_.blocks.push_back(std::move(b));
  }

  // TotalDuration, where written, must agree with the blocks.
  if (const auto it = seq_.definitions.find("TotalDuration"); it != seq_.definitions.end()) {
    double total = 0.0;
    const std::string& t = it->second;
    const auto [end, ec] = std::from_chars(t.data(), t.data() + t.size(), total);
    if (ec != std::errc() || end != t.data() + t.size())
      fail(by_name["[DEFINITIONS]"]->line, "TotalDuration \"" + t + "\" is not a number");
    const double computed = seq_.duration_s();
    // TotalDuration is printed with ~6 significant digits by the toolboxes.
    if (std::abs(total - computed) > 1e-5 * std::max(1.0, computed) + kTimeTolerance_s)
      warn("TotalDuration " + t + " s differs from the blocks' " + std::to_string(computed) + " s");
  }
}

Sequence Parser::parse() {
  split_sections();
  const Section* version = nullptr;
  for (const Section& s : sections_)
    if (s.name == "[VERSION]") version = &s;
  if (!version) fail_file("no [VERSION] section (not a Pulseq file?)");
  read_version(*version);
  check_signature();
  build();
  return std::move(seq_);
}

}  // namespace

Sequence read_pulseq_text(std::string_view text, const std::string& where, PulseqReadReport* report) {
  PulseqReadReport local;
  Parser parser(text, where, report ? *report : local);
  return parser.parse();
}

Sequence read_pulseq(const std::filesystem::path& file, PulseqReadReport* report) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    if (!std::filesystem::exists(file)) throw Error(ErrorCode::kNotFound, file.string() + ": no such file");
    throw Error(ErrorCode::kInvalidInput, file.string() + ": cannot be opened");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return read_pulseq_text(buffer.str(), file.string(), report);
}

}  // namespace mrnav::mri
