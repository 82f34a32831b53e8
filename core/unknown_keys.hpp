#pragma once
// How a strict reader names an object's unknown keys (json::ObjectReader::finish, the pipeline's
// parameter schema): each quoted as found (quote_found: a key may hold a newline), the first five,
// then how many more: "\"a\", \"b\" and 2 more".

#include <string>
#include <vector>

namespace mrnav::json {

std::string unknown_keys(const std::vector<std::string>& keys);

}  // namespace mrnav::json
