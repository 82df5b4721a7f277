// The report in a real browser: headless Chromium (Debian's `chromium`) loads index.html with no
// console message (no script errors, no resource it failed to load), keeps every section in the
// DOM it renders, and paints a screenshot that is not blank. Skipped only when chromium is not
// installed and LPBF_REQUIRE_CHROMIUM is unset (scripts/test sets it).
#include <cstdlib>
#include <regex>

#include <gtest/gtest.h>

#include "campaign/report/sections.hpp"
#include "report_fixture.hpp"

namespace {

using namespace lpbf::report::test;

std::string chromium_or_skip_reason() {
  for (const char* name : {"chromium", "chromium-browser"})
    if (const auto p = lpbf::campaign::find_program(name); !p.empty()) return p;
  return "";
}

#define REQUIRE_CHROMIUM(path)                                                                                          \
  const std::string path = chromium_or_skip_reason();                                                                   \
  if (path.empty()) {                                                                                                   \
    if (std::getenv("LPBF_REQUIRE_CHROMIUM")) FAIL() << "LPBF_REQUIRE_CHROMIUM is set but chromium is not on PATH";     \
    GTEST_SKIP() << "chromium is not installed (apt-get install chromium; set LPBF_REQUIRE_CHROMIUM=1 to fail instead)"; \
  }

// Headless Chromium on `page` (as root it needs --no-sandbox); its own profile in `dir`.
// The window is small because the screenshot is decoded in pure Python.
ProgramRun chromium(const std::string& exe, const fs::path& dir, const fs::path& page, const std::string& what,
                    const std::string& size = "900,1200") {
  return run_program({exe, "--headless", "--no-sandbox", "--disable-gpu", "--enable-logging=stderr", "--v=0",
                      "--user-data-dir=" + (dir / "profile").string(), "--window-size=" + size, what,
                      "file://" + fs::absolute(page).string()},
                     dir, 180);
}

// Console messages Chromium logged ("...:INFO:CONSOLE:12] "text", source: ..." or CONSOLE(12)).
std::vector<std::string> console_lines(const std::string& err) {
  static const std::regex console(R"(CONSOLE[:(]\d+)");
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < err.size()) {
    const auto end = std::min(err.find('\n', start), err.size());
    const std::string line = err.substr(start, end - start);
    if (std::regex_search(line, console)) out.push_back(line);
    start = end + 1;
  }
  return out;
}

// Distinct RGB(A) values and the fraction of non-white pixels of a PNG, decoded with the
// Python standard library (zlib), "<distinct> <fraction>".
std::string png_statistics(const fs::path& png, const fs::path& dir) {
  write(dir / "png_stats.py", R"py(import struct, sys, zlib
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
pos, idat, w = 8, b"", 0
while pos < len(data):
    n, kind = struct.unpack(">I4s", data[pos:pos + 8])
    body = data[pos + 8:pos + 8 + n]
    if kind == b"IHDR":
        w, h, depth, colour = struct.unpack(">IIBB", body[:10])
        assert depth == 8 and colour in (2, 6), (depth, colour)
        bpp = 3 if colour == 2 else 4
    elif kind == b"IDAT":
        idat += body
    pos += 12 + n
raw, stride = zlib.decompress(idat), w * bpp
prev, seen, nonwhite, i = bytearray(stride), set(), 0, 0
for y in range(h):
    f, line = raw[i], bytearray(raw[i + 1:i + 1 + stride])
    i += 1 + stride
    for x in range(stride):
        a = line[x - bpp] if x >= bpp else 0
        b, c = prev[x], (prev[x - bpp] if x >= bpp else 0)
        if f == 1: line[x] = (line[x] + a) & 255
        elif f == 2: line[x] = (line[x] + b) & 255
        elif f == 3: line[x] = (line[x] + (a + b) // 2) & 255
        elif f == 4:
            p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
            line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
    for x in range(0, stride, bpp):
        px = bytes(line[x:x + 3])
        seen.add(px)
        nonwhite += px != b"\xff\xff\xff"
    prev = line
print(len(seen), nonwhite / (w * h))
)py");
  const auto r = run_program({"/usr/bin/python3", "png_stats.py", png.string()}, dir);
  EXPECT_EQ(r.code, 0) << r.err;
  return r.out;
}

TEST(ReportChromium, LoadsWithoutConsoleMessagesEverySectionInTheDomScreenshotNotBlank) {
  REQUIRE_CHROMIUM(exe);
  const auto dir = scratch("report-chromium");
  report_page(full_db().db, dir);
  const fs::path page = dir / "out" / "index.html";

  const auto dom = chromium(exe, dir, page, "--dump-dom");
  ASSERT_EQ(dom.code, 0) << dom.err;
  const auto messages = console_lines(dom.err);
  EXPECT_TRUE(messages.empty()) << messages.size() << " console message(s), first: " << messages.front();
  for (const char* id : lpbf::report::kSectionIds)
    EXPECT_NE(dom.out.find(std::string("<section id=\"") + id + "\">"), std::string::npos) << id << " missing from the DOM";
  EXPECT_GE(std::count(dom.out.begin(), dom.out.end(), '\n'), 1);
  EXPECT_NE(dom.out.find("<svg"), std::string::npos) << "the plots are in the rendered DOM";

  const auto shot = chromium(exe, dir, page, "--screenshot=" + (dir / "shot.png").string());
  ASSERT_EQ(shot.code, 0) << shot.err;
  ASSERT_TRUE(fs::exists(dir / "shot.png"));
  std::istringstream stats(png_statistics(dir / "shot.png", dir));
  std::size_t distinct = 0;
  double painted = 0;
  stats >> distinct >> painted;
  RecordProperty("distinct_colours", static_cast<int>(distinct));
  EXPECT_GT(distinct, 50u) << "text, plots and the colour map give many colours";
  EXPECT_GT(painted, 0.02) << "fraction of non-white pixels";
}

// The checks above can fail: a page that logs to the console is caught, a blank page is blank.
TEST(ReportChromium, ChecksCatchAConsoleErrorAndABlankPage) {
  REQUIRE_CHROMIUM(exe);
  const auto dir = scratch("report-chromium-probe");
  write(dir / "probe.html", "<!DOCTYPE html><html><head><link rel=\"icon\" href=\"data:,\"></head><body>"
                            "<script>console.error('lpbf-console-probe')</script></body></html>");
  const auto dom = chromium(exe, dir, dir / "probe.html", "--dump-dom");
  ASSERT_EQ(dom.code, 0) << dom.err;
  const auto messages = console_lines(dom.err);
  ASSERT_EQ(messages.size(), 1u) << dom.err;
  EXPECT_NE(messages[0].find("lpbf-console-probe"), std::string::npos);
  const auto shot = chromium(exe, dir, dir / "probe.html", "--screenshot=" + (dir / "blank.png").string(), "320,240");
  ASSERT_EQ(shot.code, 0) << shot.err;
  std::istringstream stats(png_statistics(dir / "blank.png", dir));
  std::size_t distinct = 0;
  double painted = 1;
  stats >> distinct >> painted;
  EXPECT_EQ(distinct, 1u);
  EXPECT_EQ(painted, 0.0);
}

}  // namespace
