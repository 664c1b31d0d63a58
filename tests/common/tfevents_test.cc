#include "common/tfevents.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "common/error.h"

namespace skysep::tfevents {
namespace {

namespace fs = std::filesystem;

fs::path Fresh(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("skysep_tfevents_" + name);
  fs::remove_all(p);
  return p;
}

std::string Slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void Spit(const fs::path& p, const std::string& bytes) {
  std::ofstream(p, std::ios::binary | std::ios::trunc) << bytes;
}

// The fixed sequence of the golden file: two tags, three steps, values that round-trip in float.
void WriteGoldenSequence(const fs::path& p) {
  EventWriter w(p.string(), 1700000000.0);
  w.Write({"rollout/ep_rew_mean", 1, -12.5f, 1700000001.0});
  w.Write({"train/critic_loss", 100, 0.25f, 1700000002.5});
  w.Write({"rollout/ep_rew_mean", 2, -11.0f, 1700000003.0});
  w.Flush();
}

TEST(TfEventsTest, Crc32cMatchesTheCastagnoliCheckValues) {
  EXPECT_EQ(Crc32c("123456789"), 0xE3069283U);  // the standard check value
  EXPECT_EQ(Crc32c(""), 0U);
  EXPECT_EQ(Crc32c(std::string(32, '\0')), 0x8A9136AAU);    // RFC 3720 B.4: 32 bytes of zeros
  EXPECT_EQ(Crc32c(std::string(32, '\xff')), 0x62A8AB43U);  // ... and of ones
}

TEST(TfEventsTest, FramingIsLengthCrcDataCrc) {
  const std::string f = FrameRecord("abc");
  ASSERT_EQ(f.size(), 8u + 4 + 3 + 4);
  EXPECT_EQ(static_cast<unsigned char>(f[0]), 3);
  for (int i = 1; i < 8; ++i) EXPECT_EQ(f[static_cast<size_t>(i)], '\0');
  uint32_t len_crc = 0, data_crc = 0;
  for (int i = 3; i >= 0; --i) {
    len_crc = (len_crc << 8) | static_cast<unsigned char>(f[8 + static_cast<size_t>(i)]);
    data_crc = (data_crc << 8) | static_cast<unsigned char>(f[15 + static_cast<size_t>(i)]);
  }
  EXPECT_EQ(len_crc, MaskCrc(Crc32c(f.substr(0, 8))));
  EXPECT_EQ(data_crc, MaskCrc(Crc32c("abc")));
  EXPECT_EQ(f.substr(12, 3), "abc");
  // The mask: rotate right by 15, add the constant.
  EXPECT_EQ(MaskCrc(0), 0xa282ead8U);
  EXPECT_EQ(MaskCrc(1U << 15), 1U + 0xa282ead8U);
}

TEST(TfEventsTest, TheWriterMatchesTheGoldenFileByteForByte) {
  const fs::path dir = Fresh("golden");
  fs::create_directories(dir);
  WriteGoldenSequence(dir / "events.out.tfevents.1700000000.golden");
  const std::string golden = Slurp(fs::path(SKYSEP_SOURCE_DIR) / "tests/data/golden.tfevents");
  ASSERT_FALSE(golden.empty()) << "tests/data/golden.tfevents is missing";
  EXPECT_EQ(Slurp(dir / "events.out.tfevents.1700000000.golden"), golden);
}

TEST(TfEventsTest, TheReaderChecksEveryRecordAndDecodesEveryScalar) {
  const fs::path dir = Fresh("read");
  fs::create_directories(dir);
  const fs::path p = dir / "events.out.tfevents.1700000000.x";
  WriteGoldenSequence(p);
  const EventFile f = ReadEventFile(p.string());
  EXPECT_EQ(f.file_version, "brain.Event:2");
  EXPECT_EQ(f.file_wall_time, 1700000000.0);
  ASSERT_EQ(f.scalars.size(), 3u);
  EXPECT_EQ(f.scalars[1].tag, "train/critic_loss");
  EXPECT_EQ(f.scalars[1].step, 100);
  EXPECT_EQ(f.scalars[1].value, 0.25f);
  EXPECT_EQ(f.scalars[1].wall_time, 1700000002.5);
  EXPECT_EQ(f.scalars[2].value, -11.0f);
  EXPECT_EQ(ListEventFiles(dir.string()), std::vector<std::string>{p.string()});
  EXPECT_THROW(EventWriter(p.string(), 0), Error);  // written once
}

// Each damage is refused with the record's offset, or read up to it when a cut tail is allowed.
TEST(TfEventsTest, DamageIsNamedWithItsOffset) {
  const fs::path dir = Fresh("damage");
  fs::create_directories(dir);
  const fs::path p = dir / "events.out.tfevents.1.x";
  WriteGoldenSequence(p);
  const std::string good = Slurp(p);
  const size_t first = FrameRecord(std::string(good.data() + 12, good[0])).size();
  const auto error_of = [&](const std::string& bytes, bool cut_ok = false) {
    Spit(p, bytes);
    try {
      (void)ReadEventFile(p.string(), cut_ok);
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ErrorCode::kCorrupt);
      return std::string(e.what());
    }
    return std::string();
  };
  std::string flipped = good;
  flipped[first + 14] ^= 0x01;  // inside the second record's data
  EXPECT_NE(error_of(flipped).find("byte " + std::to_string(first)), std::string::npos)
      << error_of(flipped);
  EXPECT_NE(error_of(flipped).find("data's CRC"), std::string::npos);
  std::string bad_len = good;
  bad_len[first] ^= 0x40;
  EXPECT_NE(error_of(bad_len).find("length's CRC"), std::string::npos);
  const std::string cut = good.substr(0, good.size() - 5);
  EXPECT_NE(error_of(cut).find("runs past the end"), std::string::npos);
  EXPECT_EQ(error_of(cut, true), "");
  Spit(p, cut);
  EXPECT_EQ(ReadEventFile(p.string(), true).scalars.size(), 2u);
  EXPECT_NE(error_of(good.substr(first)).find("no file_version record first"), std::string::npos);
  EXPECT_THROW((void)ReadEventFile((dir / "none").string()), Error);
}

}  // namespace
}  // namespace skysep::tfevents
