// Progress of one pass: a carriage-return bar with rate and ETA when the stream is a terminal,
// otherwise a plain line at most every `interval` seconds (and at the end). A null stream makes
// it silent. Thread-safe: advance() may be called from TBB tasks.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <mutex>
#include <string>

namespace sphstream::preprocess {

class Progress {
 public:
  Progress(std::FILE* stream, std::string phase, std::uint64_t total, double interval = 5.0);
  ~Progress();
  void advance(std::uint64_t n);
  void finish();

 private:
  void print(bool final);

  std::FILE* stream_;
  std::string phase_;
  std::uint64_t total_, done_ = 0;
  bool tty_ = false, finished_ = false;
  double interval_;
  std::chrono::steady_clock::time_point start_, last_;
  std::mutex mutex_;
};

}  // namespace sphstream::preprocess
