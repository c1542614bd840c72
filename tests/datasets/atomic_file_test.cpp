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
