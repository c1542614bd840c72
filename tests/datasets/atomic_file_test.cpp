#include "dome/datasets/atomic_file.h"

#include <gtest/gtest.h>

#include "dome/datasets/error.h"
#include "support/temp_dir.h"

using namespace dome;

TEST(AtomicFile, PartialPathKeepsExtensionAndFolder) {
  auto p = partialPathFor("/a/b/image.exr");
  EXPECT_EQ(p.parent_path(), "/a/b");
  EXPECT_EQ(p.extension(), ".exr");
  EXPECT_NE(p.filename(), "image.exr");
  EXPECT_NE(partialPathFor("/a/b/image.exr"), p);  // unique per call
}

TEST(AtomicFile, WriteThenReadBack) {
  test::TempDir dir;
  std::string contents("binary\0data", 11);
  writeFileAtomically(dir / "sub/folder/f.bin", contents);
  EXPECT_EQ(readFile(dir / "sub/folder/f.bin"), contents);
  writeFileAtomically(dir / "sub/folder/f.bin", "replaced");
  EXPECT_EQ(readFile(dir / "sub/folder/f.bin"), "replaced");
  size_t entries = 0;
  for (auto& e : std::filesystem::directory_iterator(dir / "sub/folder")) entries += bool(e.is_regular_file());
  EXPECT_EQ(entries, 1u);
  EXPECT_THROW(readFile(dir / "none"), InputError);
}

// The durable writes give what the atomic ones give (what reaches the disk
// when cannot be observed here; the calls' failures would throw).
TEST(AtomicFile, DurableWriteAndCommitLeaveOnlyTheDestination) {
  test::TempDir dir;
  writeFileDurably(dir / "d/manifest.json", "{}\n");
  EXPECT_EQ(readFile(dir / "d/manifest.json"), "{}\n");
  std::filesystem::path partial = partialPathFor(dir / "d/image.png");
  writeFileAtomically(partial, "pixels");
  commitPartialDurably(partial, dir / "d/image.png");
  EXPECT_EQ(readFile(dir / "d/image.png"), "pixels");
  size_t entries = 0;
  for (auto& e : std::filesystem::directory_iterator(dir / "d")) entries += bool(e.is_regular_file());
  EXPECT_EQ(entries, 2u);
  // A partial that is not there is not renamed and says so.
  EXPECT_THROW(commitPartialDurably(dir / "d/.none.partial", dir / "d/none.png"), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir / "d/none.png"));
}
