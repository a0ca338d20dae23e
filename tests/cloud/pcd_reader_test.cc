// Tests of the PCD reader on hand-written files (the PCL cross-check is pcd_pcl_test.cc):
// organized ascii with NaN, binary with extra fields, binary_compressed with LZF built
// here, malformed headers, and declared counts and sizes at and past their limits.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "calib/cloud/scan_io.h"
#include "cloud_test_util.h"

namespace calib::cloud::test {
namespace {

// PCD written by hand: organized ascii with NaN points, binary with extra fields, and a
// lying header.
TEST(PcdTest, HandWrittenAsciiAndBinary) {
  std::string a =
      "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\n"
      "SIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 11\nHEIGHT 10\n"
      "VIEWPOINT 0 0 0 1 0 0 0\nPOINTS 110\nDATA ascii\n";
  for (int i = 0; i < 110; ++i) {
    if (i % 10 == 3) {
      a += "nan nan nan 0\n";
    } else {
      a += std::to_string(i) + " 1.25 -" + std::to_string(i) + " 4278190080\n";
    }
  }
  CloudReport r;
  auto c = ParseScan(a, ScanFormat::kUnknown, Few(), &r);
  ASSERT_TRUE(c.ok()) << c.status();
  EXPECT_EQ(r.format, ScanFormat::kPcd);
  EXPECT_EQ(r.points_in, 110u);
  EXPECT_EQ(r.non_finite_dropped, 11u);
  EXPECT_EQ(c->points[0], Eigen::Vector3f(0, 1.25f, 0));
  EXPECT_EQ(c->points[3], Eigen::Vector3f(4, 1.25f, -4));

  // Binary: an 'intensity' first, normals with COUNT 3, double x, y, z.
  std::string b =
      "VERSION .7\nFIELDS intensity x y z normal\nSIZE 2 8 8 8 4\nTYPE U F F F F\n"
      "COUNT 1 1 1 1 3\nWIDTH 100\nHEIGHT 1\nPOINTS 100\nDATA binary\n";
  for (int i = 0; i < 100; ++i) {
    Put<std::uint16_t>(&b, 7, false);
    Put<double>(&b, 0.5 * i, false);
    Put<double>(&b, -0.25 * i, false);
    Put<double>(&b, 700.0 + i, false);
    for (int k = 0; k < 3; ++k) Put<float>(&b, 0.f, false);
  }
  auto d = ParseScan(b, ScanFormat::kPcd, {});
  ASSERT_TRUE(d.ok()) << d.status();
  ASSERT_EQ(d->size(), 100u);
  EXPECT_EQ(d->points[99], Eigen::Vector3f(49.5f, -24.75f, 799.f));
  // Every truncation of the binary data is an error.
  for (std::size_t len = 0; len < b.size(); len += 13) {
    ASSERT_FALSE(ParseScan(b.substr(0, len), ScanFormat::kPcd, {}).ok()) << len;
  }
}

TEST(PcdTest, MalformedHeadersGiveReasons) {
  ExpectAllRejected(
      {
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\n", "DATA"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
           "SIZE has 2"},
          {"VERSION .7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nWIDTH 1\nDATA ascii\n1 2\n", "'z'"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nHEIGHT 2\nPOINTS 5\nDATA "
           "ascii\n",
           "POINTS 5"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA lz4\n", "DATA kind"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 3\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 3\n",
           "TYPE"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 2\nDATA ascii\n1 2 3\n4 5\n",
           "truncated"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA ascii\n1 2 q\n",
           "not a number"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 1\nDATA binary_compressed\nab",
           "truncated"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH 99999999999\nHEIGHT 1\n"
           "POINTS 99999999999\n"
           "DATA binary\n",
           "max_points"},
          {"VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWEIGHT 1\nDATA ascii\n",
           "unknown keyword"},
      },
      ScanFormat::kPcd);
}

// A PCD declaring `declared` float x, y, z points (POINTS and WIDTH), holding
// XyzRows(binary, rows).
std::string XyzPcd(bool binary, std::size_t declared, std::size_t rows) {
  return "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH " + std::to_string(declared) +
         "\nHEIGHT 1\nPOINTS " + std::to_string(declared) + "\nDATA " +
         (binary ? "binary" : "ascii") + "\n" + XyzRows(binary, rows);
}

TEST(PcdTest, DeclaredPointsAgainstRowsPresent) {
  ExpectDeclaredCountAgainstRows(&XyzPcd, ScanFormat::kPcd);
}

TEST(PcdTest, DeclaredPointsAtMaxPoints) {
  ExpectDeclaredCountAtMaxPoints(&XyzPcd, ScanFormat::kPcd);
}

TEST(PcdTest, FieldCountUpToOneMillion) {
  // One point: x y z and a padding field of COUNT values of one byte each.
  auto with_count = [](const std::string& count, std::size_t pad_bytes) {
    std::string s = "VERSION .7\nFIELDS x y z pad\nSIZE 4 4 4 1\nTYPE F F F U\nCOUNT 1 1 1 " +
                    count + "\nWIDTH 1\nHEIGHT 1\nPOINTS 1\nDATA binary\n";
    for (float v : {1.5f, -2.0f, 3.25f}) Put<float>(&s, v, false);
    s.append(pad_bytes, '\x01');
    return s;
  };
  auto at = ParseScan(with_count("1000000", 1'000'000), ScanFormat::kPcd, Few());
  ASSERT_TRUE(at.ok()) << at.status();
  EXPECT_EQ(at->points[0], Eigen::Vector3f(1.5f, -2.0f, 3.25f));
  ExpectAllRejected({{with_count("1000001", 1'000'001), "bad SIZE/TYPE/COUNT for field 'pad'"},
                     {with_count("0", 0), "bad SIZE/TYPE/COUNT for field 'pad'"}},
                    ScanFormat::kPcd);
}

// DATA binary_compressed of float x, y, z for the given raw (column-major) bytes, with
// the LZF stream and the two size words given explicitly.
std::string CompressedPcd(std::size_t points, const std::string& lzf, std::uint32_t compressed,
                          std::uint32_t uncompressed) {
  std::string s = "VERSION .7\nFIELDS x y z\nSIZE 4 4 4\nTYPE F F F\nWIDTH " +
                  std::to_string(points) + "\nHEIGHT 1\nDATA binary_compressed\n";
  Put<std::uint32_t>(&s, compressed, false);
  Put<std::uint32_t>(&s, uncompressed, false);
  return s + lzf;
}

// An LZF stream of literal runs only (at most 32 bytes each, control byte length - 1).
std::string LiteralLzf(const std::string& raw) {
  std::string lzf;
  for (std::size_t p = 0; p < raw.size(); p += 32) {
    const std::size_t len = std::min<std::size_t>(32, raw.size() - p);
    lzf.push_back(static_cast<char>(len - 1));
    lzf += raw.substr(p, len);
  }
  return lzf;
}

TEST(PcdTest, CompressedSizeWordsAtTheirBoundaries) {
  constexpr std::size_t kN = 110;
  std::string raw;  // all x, then all y, then all z
  for (int a = 0; a < 3; ++a) {
    for (std::size_t i = 0; i < kN; ++i) Put<float>(&raw, static_cast<float>(a * 500 + i), false);
  }
  const std::string lzf = LiteralLzf(raw);
  const auto c = static_cast<std::uint32_t>(lzf.size());
  const auto u = static_cast<std::uint32_t>(raw.size());
  auto exact = ParseScan(CompressedPcd(kN, lzf, c, u), ScanFormat::kPcd, Few());
  ASSERT_TRUE(exact.ok()) << exact.status();
  ASSERT_EQ(exact->size(), kN);
  EXPECT_EQ(exact->points[kN - 1], Eigen::Vector3f(kN - 1, 500 + kN - 1, 1000 + kN - 1));
  // Bytes after the declared compressed block are not read.
  auto trailing = ParseScan(CompressedPcd(kN, lzf + "zz", c, u), ScanFormat::kPcd, Few());
  ASSERT_TRUE(trailing.ok()) << trailing.status();
  EXPECT_EQ(trailing->size(), kN);
  ExpectAllRejected({{CompressedPcd(kN, lzf, c + 1, u), "truncated"},
                     {CompressedPcd(kN, lzf, c, u - 1), "uncompressed size"},
                     {CompressedPcd(kN, lzf, c, u + 1), "uncompressed size"},
                     {CompressedPcd(kN, lzf.substr(0, 7), 8, u), "truncated"}},
                    ScanFormat::kPcd);
}

TEST(PcdTest, LzfBackReferencesAtTheirBoundaries) {
  // One point (1, 2, 1): the bytes of x and y as a literal run, then z as a back
  // reference of length 4 to distance 8, the very start of the output.
  std::string xy;
  Put<float>(&xy, 1.0f, false);
  Put<float>(&xy, 2.0f, false);
  auto stream = [&](unsigned char ctrl, unsigned char offset) {
    std::string lzf(1, '\x07');  // literal run of 8 bytes
    lzf += xy;
    lzf.push_back(static_cast<char>(ctrl));
    lzf.push_back(static_cast<char>(offset));
    return CompressedPcd(1, lzf, static_cast<std::uint32_t>(lzf.size()), 12);
  };
  // Length 4 = (ctrl >> 5) + 2; distance = offset + 1.
  auto to_start = ParseScan(stream(2 << 5, 7), ScanFormat::kPcd, Few());
  ASSERT_TRUE(to_start.ok()) << to_start.status();
  EXPECT_EQ(to_start->points[0], Eigen::Vector3f(1, 2, 1));
  auto to_y = ParseScan(stream(2 << 5, 3), ScanFormat::kPcd, Few());
  ASSERT_TRUE(to_y.ok()) << to_y.status();
  EXPECT_EQ(to_y->points[0], Eigen::Vector3f(1, 2, 2));
  ExpectAllRejected({{stream(2 << 5, 8), "corrupt LZF"},   // one byte before the output
                     {stream(3 << 5, 7), "corrupt LZF"},   // one byte past its end
                     {stream(1 << 5, 7), "corrupt LZF"}},  // one byte short of filling it
                    ScanFormat::kPcd);
  // A long back reference (ctrl >> 5 == 7: one extension byte adds to the length),
  // overlapping what it writes: one zero byte, then 11 copies of it.
  auto long_ref = [](unsigned char extension) {
    const std::string lzf{'\x00', '\x00', static_cast<char>(0xE0), static_cast<char>(extension),
                          '\x00'};
    return CompressedPcd(1, lzf, static_cast<std::uint32_t>(lzf.size()), 12);
  };
  auto zeros = ParseScan(long_ref(2), ScanFormat::kPcd, Few());
  ASSERT_TRUE(zeros.ok()) << zeros.status();
  EXPECT_EQ(zeros->points[0], Eigen::Vector3f(0, 0, 0));
  ExpectAllRejected({{long_ref(3), "corrupt LZF"}, {long_ref(1), "corrupt LZF"}}, ScanFormat::kPcd);
}

TEST(PcdTest, CompressedWithLiteralOnlyLzfAndCorruption) {
  // An LZF stream of literal runs only (valid LZF, written here independently of the
  // decoder): 32-byte runs with control byte 31.
  const int n = 120;
  std::string raw;
  // Column-major: all x, then all y, then all z.
  for (int a = 0; a < 3; ++a) {
    for (int i = 0; i < n; ++i) Put<float>(&raw, static_cast<float>(a * 1000 + i), false);
  }
  const std::string lzf = LiteralLzf(raw);
  const std::string s =
      CompressedPcd(static_cast<std::size_t>(n), lzf, static_cast<std::uint32_t>(lzf.size()),
                    static_cast<std::uint32_t>(raw.size()));
  auto c = ParseScan(s, ScanFormat::kPcd, {});
  ASSERT_TRUE(c.ok()) << c.status();
  ASSERT_EQ(c->size(), static_cast<std::size_t>(n));
  EXPECT_EQ(c->points[17], Eigen::Vector3f(17, 1017, 2017));
  // A back reference before the start of the output, a run past the end, a wrong size.
  std::string bad = s;
  const std::size_t data0 = s.size() - lzf.size();
  bad[data0] = static_cast<char>(0xE0);  // long back reference at offset 0
  EXPECT_FALSE(ParseScan(bad, ScanFormat::kPcd, {}).ok());
  EXPECT_FALSE(ParseScan(s.substr(0, s.size() - 5), ScanFormat::kPcd, {}).ok());
  std::string wrong = s;
  wrong[data0 - 4] = static_cast<char>(wrong[data0 - 4] + 4);
  EXPECT_FALSE(ParseScan(wrong, ScanFormat::kPcd, {}).ok());
  std::mt19937_64 rng(5);
  for (int trial = 0; trial < 2000; ++trial) {
    std::string t = s;
    t[rng() % t.size()] = static_cast<char>(rng() & 0xff);
    auto r = ParseScan(t, ScanFormat::kPcd, Few());
    if (r.ok()) {
      EXPECT_LE(r->size(), static_cast<std::size_t>(n));  // a flip may make a NaN
    }
  }
}

}  // namespace
}  // namespace calib::cloud::test
