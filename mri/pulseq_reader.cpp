// The Pulseq reader: the file split into sections, [VERSION], [SIGNATURE],
// [DEFINITIONS] and [SHAPES]; the event tables are read in pulseq_events.cpp,
// the blocks in pulseq_blocks.cpp.

#include "mri/pulseq_reader.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "mri/internal/pulseq_parser.hpp"
#include "mri/md5.hpp"

namespace mrnav::mri {
namespace detail {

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

void Parser::index_sections() {
  for (const Section& s : sections_) {
    if (s.name.rfind("extension ", 0) == 0) {
      extension_sections_.push_back(&s);
      continue;
    }
    if (by_name_.count(s.name)) fail(s.line, "section " + s.name + " appears twice");
    by_name_[s.name] = &s;
  }
  static const char* kKnown[] = {"[VERSION]", "[DEFINITIONS]", "[BLOCKS]", "[RF]", "[GRADIENTS]", "[TRAP]",
                                 "[ADC]", "[DELAYS]", "[EXTENSIONS]", "[SHAPES]", "[SIGNATURE]"};
  for (const auto& [name, s] : by_name_)
    if (std::find(std::begin(kKnown), std::end(kKnown), name) == std::end(kKnown))
      warn("line " + std::to_string(s->line) + ": unknown section " + name + " skipped");
}

const Section* Parser::section(const char* name) const {
  const auto it = by_name_.find(name);
  return it == by_name_.end() ? nullptr : it->second;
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

}  // namespace detail

Sequence read_pulseq_text(std::string_view text, const std::string& where, PulseqReadReport* report) {
  PulseqReadReport local;
  detail::Parser parser(text, where, report ? *report : local);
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
