// Terminal-safe text: control characters and invalid UTF-8 are escaped, printable UTF-8 is not.
#include <gtest/gtest.h>

#include "solver/base/printable.hpp"

using lpbf::is_printable;
using lpbf::printable;
using lpbf::printable_lines;

TEST(Probe19, Item25_PrintableLeavesPlainAndUtf8TextAlone) {
  EXPECT_EQ(printable("quickstart-1 (P = 150 W)"), "quickstart-1 (P = 150 W)");
  EXPECT_EQ(printable("Ti-6Al-4V \xce\xb1'-martensite \xe2\x80\x94 \xf0\x9f\x94\xa5"),
            "Ti-6Al-4V \xce\xb1'-martensite \xe2\x80\x94 \xf0\x9f\x94\xa5");
  EXPECT_TRUE(is_printable("\xc3\xa9t\xc3\xa9"));
  EXPECT_EQ(printable(""), "");
}

TEST(Probe19, Item25_PrintableEscapesControlCharacters) {
  EXPECT_EQ(printable("a\x1b]0;pwned\x07z"), "a\\e]0;pwned\\x07z");
  EXPECT_EQ(printable("x\ny\tz\r"), "x\\ny\\tz\\r");
  EXPECT_EQ(printable(std::string("a\0b", 3)), "a\\x00b");
  EXPECT_EQ(printable("del\x7f"), "del\\x7f");
  EXPECT_EQ(printable("csi\xc2\x9b" "2J"), "csi\\u009b2J");  // C1 CSI, UTF-8 encoded
  EXPECT_FALSE(is_printable("name\x1b[2J"));
}

TEST(Probe19, Item25_PrintableEscapesInvalidUtf8Bytes) {
  EXPECT_EQ(printable("raw \x9b" "2J"), "raw \\x9b2J");          // a lone C1 byte is not UTF-8
  EXPECT_EQ(printable("\xc0\xaf"), "\\xc0\\xaf");               // overlong '/'
  EXPECT_EQ(printable("\xed\xa0\x80"), "\\xed\\xa0\\x80");       // a surrogate
  EXPECT_EQ(printable("cut \xe2\x80"), "cut \\xe2\\x80");        // truncated sequence
  EXPECT_EQ(printable("\xf4\x90\x80\x80"), "\\xf4\\x90\\x80\\x80");  // above U+10FFFF
}

TEST(Probe19, Item25_PrintableLinesKeepsNewlinesAndTabsOnly) {
  EXPECT_EQ(printable_lines("line 1\n\tline 2\x1b[31m\r\n"), "line 1\n\tline 2\\e[31m\\r\n");
}
