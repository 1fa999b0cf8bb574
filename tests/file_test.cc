// io/file.h: inputs only from regular files of bounded size, outputs only over files.
#include "io/file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "io/png_io.h"
#include "tests/test_util.h"

namespace pulsevs::io {
namespace {

namespace fs = std::filesystem;
using test::ErrorOf;
using test::ReadFile;

fs::path Dir() { return test::TempDir("file_test"); }

TEST(ReadRegularFile, ReadsWholeFiles) {
  const std::string p = test::WriteFile(Dir(), "a.txt", std::string("x\0y", 3));
  EXPECT_EQ(ReadRegularFile(p), std::string("x\0y", 3));
  EXPECT_EQ(ReadRegularFile(test::WriteFile(Dir(), "empty.txt", "")), "");
}

TEST(ReadRegularFile, RefusesWhatIsNotARegularFile) {
  EXPECT_EQ(ErrorOf([] { ReadRegularFile("/nonexistent/x.yaml"); }),
            "/nonexistent/x.yaml: cannot read: no such file");
  const fs::path d = Dir() / "a-folder";
  fs::create_directories(d);
  EXPECT_EQ(ErrorOf([&] { ReadRegularFile(d.string()); }),
            d.string() + ": is a directory, expected a regular file");
  const fs::path fifo = Dir() / "fifo";
  fs::remove(fifo);
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // Refused at once: opening a FIFO with no writer must not block.
  EXPECT_EQ(ErrorOf([&] { ReadRegularFile(fifo.string()); }),
            fifo.string() + ": is a FIFO, expected a regular file");
  EXPECT_EQ(ErrorOf([] { ReadRegularFile("/dev/null"); }),
            "/dev/null: is a character device, expected a regular file");
  EXPECT_EQ(ErrorOf([] { ReadRegularFile(""); }), "expected a file path, got ''");
}

TEST(ReadRegularFile, RefusesFilesOverTheLimit) {
  const std::string p = test::WriteFile(Dir(), "big.txt", std::string(101, 'a'));
  EXPECT_EQ(ReadRegularFile(p, 101).size(), 101u);
  EXPECT_NE(ErrorOf([&] { ReadRegularFile(p, 100); }).find("101 bytes, more than the 100"),
            std::string::npos);
}

// --out is judged before any work: what is there, whether it can be written or created.
TEST(CheckOutputDir, SaysWhatIsWrongWithTheFolder) {
  const fs::path d = Dir() / "outs";
  fs::create_directories(d);
  EXPECT_TRUE(CheckOutputDir("run", d.string()));
  EXPECT_FALSE(CheckOutputDir("run", (d / "new" / "deeper").string()));
  EXPECT_NE(ErrorOf([] { CheckOutputDir("run", "/dev/null"); }).find("character device"),
            std::string::npos);
  const std::string file = (d / "plain.txt").string();
  std::ofstream(file) << "x";
  EXPECT_NE(ErrorOf([&] { CheckOutputDir("run", file + "/sub"); }).find("is a regular file"),
            std::string::npos)
      << ErrorOf([&] { CheckOutputDir("run", file + "/sub"); });
  const std::string long_name = (d / std::string(300, 'a')).string();
  EXPECT_NE(ErrorOf([&] { CheckOutputDir("run", long_name); }).find("NAME_MAX"), std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckOutputDir("run", ""); }).find("empty path"), std::string::npos);
  EXPECT_NE(ErrorOf([] { CheckOutputDir("vary", "/dev/null/x"); }).find("vary: --out /dev/null/x"),
            std::string::npos);
}

TEST(WriteFileAtomic, ReplacesWholeFiles) {
  const std::string p = test::WriteFile(Dir(), "atomic.txt", "old contents that are longer");
  WriteFileAtomic(p, "new");
  EXPECT_EQ(ReadFile(p), "new");
  const std::string fresh = (Dir() / "fresh.txt").string();
  fs::remove(fresh);
  WriteFileAtomic(fresh, "made");
  EXPECT_EQ(ReadFile(fresh), "made");
  for (const auto& e : fs::directory_iterator(Dir())) {  // no temporary left behind
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST(WriteFileAtomic, NeverReplacesWhatIsNotAFile) {
  EXPECT_EQ(ErrorOf([] { WriteFileAtomic("/dev/null", "x"); }),
            "/dev/null: is a character device, expected a regular file or a new path (outputs "
            "replace only files)");
  struct stat st;
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));  // still the device
  const fs::path d = Dir() / "out-folder";
  fs::create_directories(d);
  EXPECT_NE(ErrorOf([&] { WriteFileAtomic(d.string(), "x"); }).find("is a directory"),
            std::string::npos);
  EXPECT_TRUE(fs::is_directory(d));
  EXPECT_EQ(ErrorOf([] { WriteFileAtomic("", "x"); }), "expected an output file path, got ''");
  EXPECT_NE(ErrorOf([] {
              WriteFileAtomic("/nonexistent/dir/out.csv", "x");
            }).find("/nonexistent/dir/out.csv: cannot create a file beside it"),
            std::string::npos);
}

TEST(AtomicFile, AppearsWholeAtCommitOrNotAtAll) {
  const std::string p = (Dir() / "piecewise.csv").string();
  fs::remove(p);
  {
    AtomicFile f(p);
    f.Write("a,b\n");
    EXPECT_FALSE(fs::exists(p));  // nothing at the path before Commit
  }                               // abandoned: no file, no temporary
  EXPECT_FALSE(fs::exists(p));
  for (const auto& e : fs::directory_iterator(Dir())) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  AtomicFile f(p);
  f.Write("a,b\n");
  f.Write(std::string("1,2\n"));
  f.Commit();
  EXPECT_EQ(ReadFile(p), "a,b\n1,2\n");
}

// Images written on the worker thread arrive whole and in order; a failure is reported by
// Flush (naming the file) without stopping the images after it.
TEST(BackgroundPngWriter, WritesEveryImageAndReportsTheFirstFailure) {
  const fs::path dir = fs::temp_directory_path() / ("pulsevs_bgpng_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir / "a_directory.png");  // an output path that is not a file
  std::vector<Image8> images;
  for (int k = 0; k < 12; ++k) {
    Image8 img;
    img.Resize(31 + k, 17, k % 2 ? 3 : 1);
    // RGB pixels are gray (R = G = B), so that reading them back as gray is exact.
    for (std::size_t i = 0; i < img.data.size(); ++i) {
      img.data[i] = (i / img.channels * 7 + k) % 251;
    }
    images.push_back(img);
  }
  {
    BackgroundPngWriter w(2);  // fewer slots than images: Submit must wait, not drop
    for (int k = 0; k < 6; ++k) w.Submit((dir / (std::to_string(k) + ".png")).string(), images[k]);
    w.Submit((dir / "a_directory.png").string(), images[6]);
    for (int k = 7; k < 12; ++k) w.Submit((dir / (std::to_string(k) + ".png")).string(), images[k]);
    try {
      w.Flush();
      ADD_FAILURE() << "expected the failure to write a_directory.png";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("a_directory.png"), std::string::npos) << e.what();
    }
    EXPECT_NO_THROW(w.Flush());  // reported once
    w.Submit((dir / "last.png").string(), images[0]);
  }  // the destructor waits for last.png
  for (int k = 0; k < 12; ++k) {
    if (k == 6) continue;
    const Image8 back = ReadPngGray((dir / (std::to_string(k) + ".png")).string());
    ASSERT_EQ(back.width, images[k].width) << k;
    ASSERT_EQ(back.height, images[k].height) << k;
    std::vector<std::uint8_t> gray;
    for (std::size_t i = 0; i < images[k].data.size(); i += images[k].channels) {
      gray.push_back(images[k].data[i]);
    }
    EXPECT_EQ(back.data, gray) << k;
  }
  EXPECT_EQ(ReadPngGray((dir / "last.png").string()).data, images[0].data);
  fs::remove_all(dir);
}

// A writer that is never used flushes and is destroyed without a hang or an error.
// ReadPng keeps what was stored: RGB pixels as RGB, gray as gray, bit for bit.
TEST(ReadPng, ReadsGrayAndColourAsStored) {
  for (int channels : {1, 3}) {
    Image8 img;
    img.Resize(23, 9, channels);
    for (std::size_t i = 0; i < img.data.size(); ++i) img.data[i] = (i * 37 + channels) % 256;
    const std::string p = (Dir() / ("read_png_" + std::to_string(channels) + ".png")).string();
    WritePng(p, img);
    const Image8 back = ReadPng(p);
    EXPECT_EQ(back.width, 23);
    EXPECT_EQ(back.height, 9);
    EXPECT_EQ(back.channels, channels);
    EXPECT_EQ(back.data, img.data) << channels;
  }
}

TEST(BackgroundPngWriter, UnusedWriterFlushesAndCloses) {
  BackgroundPngWriter w;
  EXPECT_NO_THROW(w.Flush());
}

}  // namespace
}  // namespace pulsevs::io
