#pragma once
/// @file
/// Progress of a long command for a person: on a terminal one line rewritten in place (at most
/// five times a second), elsewhere (a log, a pipe, CI) plain lines, one each time another tenth
/// of the work is done. Each says how far it is and when it should end (ETA from the wall time
/// so far, assuming the rest goes at the same pace).

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <sstream>
#include <string>

namespace rhomp {

class Progress {
 public:
  /// `total`: the amount of work (simulated seconds, cases, cells); `terminal`: rewrite one line
  /// (default: whether stderr is a terminal).
  Progress(std::ostream& out, std::string label, double total, bool terminal = isatty(fileno(stderr)) != 0)
      : out_(out), label_(std::move(label)), total_(total), terminal_(terminal), started_(Clock::now()), last_(started_) {}

  /// `done` of the total; `what` says it for a person ("t = 12.3 / 36.0 s", "case 5/20").
  void update(double done, const std::string& what) {
    const Clock::time_point now = Clock::now();
    if (terminal_) {
      if (now - last_ < std::chrono::milliseconds(200) && done < total_) return;
      out_ << "\r" << label_ << ": " << what << eta(done) << "\x1b[K" << std::flush;
      shown_ = true;
    } else {
      const int tenth = total_ > 0 ? static_cast<int>(std::floor(10.0 * done / total_)) : 10;
      if (tenth <= tenths_) return;
      tenths_ = tenth;
      out_ << label_ << ": " << what << eta(done) << "\n" << std::flush;
    }
    last_ = now;
  }
  /// Clears the terminal line (so that what follows starts on a clean one).
  void finish() {
    if (terminal_ && shown_) out_ << "\r\x1b[K" << std::flush;
    shown_ = false;
  }
  /// ", ETA 12 s" (or min, h) from the pace so far; empty before any progress.
  std::string eta(double done) const {
    if (!(done > 0) || done >= total_) return "";
    const double elapsed = std::chrono::duration<double>(Clock::now() - started_).count();
    const double left = elapsed * (total_ - done) / done;
    std::ostringstream text;
    text << ", ETA ";
    if (left < 90)
      text << std::lround(left) << " s";
    else if (left < 5400)
      text << std::lround(left / 60) << " min";
    else
      text << std::lround(left / 360) / 10.0 << " h";
    return text.str();
  }

 private:
  using Clock = std::chrono::steady_clock;
  std::ostream& out_;
  std::string label_;
  double total_;
  bool terminal_, shown_ = false;
  Clock::time_point started_, last_;
  int tenths_ = 0;
};

}  // namespace rhomp
