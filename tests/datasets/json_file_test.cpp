#include "dome/datasets/json_file.h"

#include "dome/datasets/atomic_file.h"
#include "support/input_error.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

namespace dome {
namespace {

TEST(JsonFile, ReadsTheValueAndNamesTheFileOnFailure) {
  test::TempDir dir;
  writeFileAtomically(dir / "good.json", "{\"a\": [1, 2.5], \"b\": \"x\"}\n");
  const nlohmann::json j = readJsonFile(dir / "good.json");
  EXPECT_EQ(j, nlohmann::json({{"a", {1, 2.5}}, {"b", "x"}}));

  const std::string missing = (dir / "missing.json").string();
  EXPECT_EQ(test::inputErrorOf([&] { readJsonFile(missing); }), missing + ": cannot open file");

  // The parser's own message follows, with the line and column it stopped at.
  writeFileAtomically(dir / "bad.json", "{\"a\": 1,\n \"b\": }\n");
  const std::string bad = (dir / "bad.json").string();
  const std::string message = test::inputErrorOf([&] { readJsonFile(bad); });
  EXPECT_EQ(message.rfind(bad + ": not valid JSON: ", 0), 0u) << message;
  EXPECT_NE(message.find("line 2"), std::string::npos) << message;

  writeFileAtomically(dir / "empty.json", "");
  const std::string empty = (dir / "empty.json").string();
  EXPECT_EQ(test::inputErrorOf([&] { readJsonFile(empty); }).rfind(empty + ": not valid JSON: ", 0), 0u);

  // A number past double's range is the parser's out_of_range, not a parse_error.
  writeFileAtomically(dir / "huge.json", "{\"t\": [1e999, 0, 0]}\n");
  const std::string huge = (dir / "huge.json").string();
  EXPECT_EQ(test::inputErrorOf([&] { readJsonFile(huge); }).rfind(huge + ": not valid JSON: ", 0), 0u);
}

}  // namespace
}  // namespace dome
