// dome-btf's command line conventions: --version names the tool and every
// subcommand takes -q/--quiet (issue 26: " 0.1.0", and import and decompress
// refused -q).
#include "dome/cli/version.h"
#include "support/temp_dir.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>
#include <vector>

int runBtfTool(int argc, char** argv);

namespace {

int run(std::vector<std::string> args) {
  args.insert(args.begin(), "dome-btf");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  return runBtfTool(int(argv.size()), argv.data());
}

TEST(BtfTool, VersionNamesTheTool) {
  testing::internal::CaptureStdout();
  const int code = run({"--version"});
  const std::string out = testing::internal::GetCapturedStdout();
  EXPECT_EQ(code, 0);
  EXPECT_EQ(out, std::string("dome-btf ") + DOME_VERSION_STRING + "\n");
}

TEST(BtfTool, EverySubcommandTakesQuiet) {
  dome::test::TempDir dir;
  auto at = [&](const char* name) { return (dir / name).string(); };
  ASSERT_EQ(run({"synth", at("s.btf"), "--size", "4", "--rings", "2", "-q"}), 0);
  EXPECT_EQ(run({"export", at("s.btf"), at("u.btf"), "-c", "4", "--chroma-components", "2", "-q"}), 0);
  EXPECT_EQ(run({"import", at("u.btf"), at("i.btf"), "-q"}), 0);
  EXPECT_EQ(run({"import", at("u.btf"), at("j.btf"), "--quiet"}), 0);
  EXPECT_EQ(run({"compress", at("s.btf"), at("c.btf"), "--codec", "pca", "-c", "2", "-q"}), 0);
  EXPECT_EQ(run({"decompress", at("c.btf"), at("d.btf"), "-q"}), 0);
  EXPECT_EQ(run({"decompress", at("c.btf"), at("e.btf"), "--quiet"}), 0);
  testing::internal::CaptureStdout();  // info prints what the file holds
  EXPECT_EQ(run({"info", at("d.btf"), "-q"}), 0);
  testing::internal::GetCapturedStdout();
}

// A path that cannot be followed is bad input (exit 2) naming the path, not
// a failure (exit 1) with the library's text.
TEST(BtfTool, ASymlinkLoopIsBadInputNamingThePath) {
  dome::test::TempDir dir;
  std::filesystem::create_symlink(dir / "b", dir / "a");
  std::filesystem::create_symlink(dir / "a", dir / "b");
  testing::internal::CaptureStderr();
  const int code = run({"info", (dir / "a").string()});
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(code, 2);
  EXPECT_NE(err.find((dir / "a").string()), std::string::npos) << err;
  EXPECT_NE(err.find("error"), std::string::npos) << err;
}

}  // namespace
