#include "dome/datasets/json_keys.h"

#include "dome/datasets/error.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <numeric>

namespace dome {

namespace {

// Edit distance (insertions, deletions, substitutions; case-insensitive).
size_t editDistance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), size_t(0));
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t diagonal = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t above = row[j];
      const bool same = std::tolower(static_cast<unsigned char>(a[i - 1])) ==
                        std::tolower(static_cast<unsigned char>(b[j - 1]));
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

void requireKnownKeys(const nlohmann::json& object, const std::vector<std::string>& known, const std::string& where) {
  if (!object.is_object()) return;
  for (const auto& item : object.items()) {
    const std::string& key = item.key();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    // A suggestion only when it is plausibly the same word mistyped.
    std::string nearest;
    size_t best = std::max<size_t>(2, key.size() / 3) + 1;
    for (const std::string& k : known) {
      const size_t d = editDistance(key, k);
      if (d < best) best = d, nearest = k;
    }
    std::string message = where + ": unknown key \"" + key + "\"";
    if (!nearest.empty()) {
      message += " (did you mean \"" + nearest + "\"?)";
    } else {
      std::vector<std::string> sorted = known;
      std::sort(sorted.begin(), sorted.end());
      message += " (known keys:";
      for (size_t i = 0; i < sorted.size(); ++i) message += (i ? ", " : " ") + sorted[i];
      message += ")";
    }
    throw InputError(message);
  }
}

void requireKnownKeys(const nlohmann::json& object, std::initializer_list<const char*> known, const std::string& where) {
  requireKnownKeys(object, std::vector<std::string>(known.begin(), known.end()), where);
}

}  // namespace dome
