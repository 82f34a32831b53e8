#include "tools/record_table.hpp"

#include <algorithm>
#include <cstdio>
#include <map>
#include <utility>

namespace mrnav::tools {
namespace {

std::string cell(const json::Json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer() || v.is_number_unsigned()) return v.dump();
  if (v.is_number()) {
    char text[32];
    std::snprintf(text, sizeof text, "%.9g", v.get<double>());
    return text;
  }
  return csv_quoted(v.get<std::string>());
}

}  // namespace

std::string csv_quoted(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
  return quoted + "\"";
}

namespace {

// (column, cell) of every scalar in `v`, depth first; a work list, not recursion.
std::vector<std::pair<std::string, std::string>> flatten(const json::Json& record) {
  std::vector<std::pair<std::string, std::string>> out;
  std::vector<std::pair<std::string, const json::Json*>> todo;
  for (auto it = record.items().begin(); it != record.items().end(); ++it) todo.emplace_back(it.key(), &it.value());
  std::reverse(todo.begin(), todo.end());
  while (!todo.empty()) {
    const auto [name, v] = todo.back();
    todo.pop_back();
    if (!v->is_array() && !v->is_object()) {
      out.emplace_back(name, cell(*v));
      continue;
    }
    std::vector<std::pair<std::string, const json::Json*>> children;
    if (v->is_array()) {
      for (std::size_t i = 0; i < v->size(); ++i) children.emplace_back(name + "_" + std::to_string(i), &(*v)[i]);
    } else {
      for (auto it = v->items().begin(); it != v->items().end(); ++it) children.emplace_back(name + "." + it.key(), &it.value());
    }
    todo.insert(todo.end(), children.rbegin(), children.rend());
  }
  return out;
}

}  // namespace

std::string records_csv(const std::vector<json::Json>& records) {
  std::vector<std::string> columns;
  std::map<std::string, std::size_t> index;
  std::vector<std::vector<std::pair<std::string, std::string>>> rows;
  for (const json::Json& r : records) {
    rows.push_back(flatten(r));
    for (const auto& [name, value] : rows.back())
      if (index.emplace(name, columns.size()).second) columns.push_back(name);
  }
  std::string csv;
  for (std::size_t c = 0; c < columns.size(); ++c) csv += (c ? "," : "") + columns[c];
  csv += "\n";
  for (const auto& row : rows) {
    std::vector<std::string> cells(columns.size());
    for (const auto& [name, value] : row) cells[index.at(name)] = value;
    for (std::size_t c = 0; c < cells.size(); ++c) csv += (c ? "," : "") + cells[c];
    csv += "\n";
  }
  return csv;
}

}  // namespace mrnav::tools
