#include <gtest/gtest.h>

#include <sstream>

#include "core/progress.hpp"
#include "core/strings.hpp"

using namespace motionlab;

TEST(Progress, LogModePrintsPeriodicLinesWithRateAndEta) {
  std::ostringstream out;
  double now = 0;
  ProgressOptions o;
  o.out = &out;
  o.tty = 0;
  o.log_interval_s = 10;
  o.clock = [&] { return now; };
  o.unit = "samples";
  {
    Progress p("prepare", 100, o);
    for (int i = 0; i < 100; ++i) {
      now += 0.5;  // 2 samples/s
      p.advance();
    }
    p.set_status("ok");
  }
  const auto lines = split(out.str(), '\n');
  // 50 s of work: a line at 10, 20, 30 and 40 s, then the final line.
  ASSERT_EQ(lines.size(), 5u + 1u);  // trailing empty part after the last newline
  EXPECT_NE(lines[0].find("prepare 20/100 (20%) 2 samples/s, elapsed 00:10, ETA 00:40"), std::string::npos) << lines[0];
  EXPECT_NE(lines[4].find("100/100 (100%)"), std::string::npos) << lines[4];
  EXPECT_NE(lines[4].find("| ok"), std::string::npos);
  EXPECT_EQ(lines[4].find("ETA"), std::string::npos);
}

TEST(Progress, TtyModeRedrawsOneLine) {
  std::ostringstream out;
  double now = 0;
  ProgressOptions o;
  o.out = &out;
  o.tty = 1;
  o.clock = [&] { return now; };
  Progress p("train", 4, o);
  now = 1;
  p.advance(2);
  p.finish();
  p.finish();  // idempotent
  const std::string s = out.str();
  EXPECT_NE(s.find("\r\033[Ktrain [############............] 2/4 (50%)"), std::string::npos) << s;
  EXPECT_EQ(std::count(s.begin(), s.end(), '\n'), 1);
}

TEST(Progress, FormatsDurations) {
  EXPECT_EQ(Progress::format_duration(0), "00:00");
  EXPECT_EQ(Progress::format_duration(61), "01:01");
  EXPECT_EQ(Progress::format_duration(3723), "1:02:03");
  EXPECT_EQ(Progress::format_duration(-1), "--:--");
}
