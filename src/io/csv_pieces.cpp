/// \file csv_pieces.cpp
/// Chunked, parallel front end of the CSV readers (csv_pieces.hpp).

#include "io/csv_pieces.hpp"

#include <algorithm>
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstring>
#include <functional>
#include <istream>
#include <mutex>
#include <thread>
#include <vector>

#include "balcal/batch.hpp"

namespace balcal::app::csv {

unsigned reader_threads(unsigned requested) noexcept {
  if (requested == 0) requested = std::thread::hardware_concurrency();
  return std::clamp(requested, 1u, balcal::max_batch_threads);
}

namespace {

/// The bytes of a stream, read into one of two buffers while the other one's pieces are parsed.
class ChunkSource {
 public:
  ChunkSource(std::istream& in, std::size_t chunk_bytes) : in_(in) {
    for (std::vector<char>& b : buffers_) b.resize(chunk_bytes);
  }

  /// Fills buffer `b` (after the bytes already there) until it is full or the stream ends, and
  /// returns the length of its whole lines: up to the last '\n', or everything at the end of a
  /// stream that did not fail (its last line may lack the '\n'). A line longer than the buffer
  /// grows it: the line is held whole.
  std::size_t fill(int b) {
    std::vector<char>& buffer = buffers_[b];
    for (;;) {
      // std::istream::read fills the buffer unless the stream ends: chunks (and so the pieces)
      // do not depend on how the bytes arrive (file or pipe).
      while (!at_end_ && filled_[b] < buffer.size()) {
        in_.read(buffer.data() + filled_[b],
                 static_cast<std::streamsize>(buffer.size() - filled_[b]));
        filled_[b] += static_cast<std::size_t>(in_.gcount());
        if (!in_) {
          at_end_ = true;
          failed_ = in_.bad();
        }
      }
      if (at_end_ && !failed_) return filled_[b];
      const std::size_t last = std::string_view(buffer.data(), filled_[b]).rfind('\n');
      if (last != std::string_view::npos || at_end_)
        return last == std::string_view::npos ? 0 : last + 1;
      buffer.resize(2 * buffer.size());
    }
  }

  /// Moves the bytes of buffer `b` after `whole` (a partial line) to the start of the other one.
  void carry(int b, std::size_t whole) {
    const std::size_t rest = filled_[b] - whole;
    std::vector<char>& to = buffers_[1 - b];
    if (to.size() < rest) to.resize(rest);
    std::memcpy(to.data(), buffers_[b].data() + whole, rest);
    filled_[1 - b] = rest;
    filled_[b] = 0;
  }

  [[nodiscard]] std::string_view bytes(int b, std::size_t n) const noexcept {
    return {buffers_[b].data(), n};
  }
  [[nodiscard]] bool at_end() const noexcept { return at_end_; }
  [[nodiscard]] bool failed() const noexcept { return failed_; }

 private:
  std::istream& in_;
  std::array<std::vector<char>, 2> buffers_;
  std::array<std::size_t, 2> filled_{};
  bool at_end_ = false;
  bool failed_ = false;
};

/// `text` (whole lines) cut at the first line end after every piece_bytes, into at most
/// pieces_max pieces (the last one takes the rest).
void cut_pieces(std::string_view text, std::size_t piece_bytes, std::size_t pieces_max,
                std::vector<std::string_view>& pieces) {
  pieces.clear();
  while (!text.empty()) {
    std::size_t cut = text.size();
    if (text.size() > piece_bytes && pieces.size() + 1 < pieces_max) {
      const std::size_t end = text.find('\n', piece_bytes - 1);
      cut = end == std::string_view::npos ? text.size() : end + 1;
    }
    pieces.push_back(text.substr(0, cut));
    text.remove_prefix(cut);
  }
}

/// Threads kept for the whole read: each start() has every one call job(worker) once; wait()
/// returns when all have. (Starting threads per chunk cost about 70 µs each on a busy 2-core
/// VM: 2 × 170 chunks of a 173 MB turntable file.)
class WorkerPool {
 public:
  WorkerPool(unsigned threads, std::function<void(unsigned)> job) : job_(std::move(job)) {
    threads_.reserve(threads);
    for (unsigned w = 0; w < threads; ++w) {
      try {
        threads_.emplace_back([this, w] { loop(w); });
      } catch (...) {
        break;  // fewer threads: the pieces left run on the others
      }
    }
  }
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;
  ~WorkerPool() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (std::thread& t : threads_) t.join();
  }

  [[nodiscard]] std::size_t size() const noexcept { return threads_.size(); }

  void start() {
    {
      const std::lock_guard<std::mutex> lock(mutex_);
      running_ = threads_.size();
      ++generation_;
    }
    wake_.notify_all();
  }

  void wait() {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return running_ == 0; });
  }

 private:
  void loop(unsigned worker) {
    unsigned seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      job_(worker);
      const std::lock_guard<std::mutex> lock(mutex_);
      if (--running_ == 0) done_.notify_one();
    }
  }

  std::function<void(unsigned)> job_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  std::size_t running_ = 0;
  unsigned generation_ = 0;
  bool stop_ = false;
};

}  // namespace

bool read_pieces(std::istream& in, const PieceOptions& options, const PieceWork& work,
                 const PieceCommit& commit) {
  const std::size_t piece_bytes = std::max<std::size_t>(options.piece_bytes, 1);
  const std::size_t pieces_max = std::max<std::size_t>(options.pieces_per_chunk, 1);
  const unsigned threads = std::clamp(options.threads, 1u, balcal::max_batch_threads);
  ChunkSource source(in, piece_bytes * pieces_max);
  std::array<std::vector<std::string_view>, 2> pieces;
  std::atomic<std::size_t> next{0};
  const std::vector<std::string_view>* chunk = nullptr;  // the chunk being parsed
  std::size_t base = 0;                                  // its first result slot
  const auto run = [&](unsigned worker) {
    for (std::size_t k = next.fetch_add(1); k < chunk->size(); k = next.fetch_add(1))
      work(worker, base + k, (*chunk)[k]);
  };
  int current = 0;
  std::size_t whole = source.fill(current);
  if (source.at_end()) {
    // The whole stream in one chunk: parsed with the calling thread's help.
    cut_pieces(source.bytes(current, whole), piece_bytes, pieces_max, pieces[current]);
    chunk = &pieces[current];
    std::vector<std::thread> helpers;
    for (unsigned w = 1; w < std::min<std::size_t>(threads, chunk->size()); ++w) {
      try {
        helpers.emplace_back(run, w);
      } catch (...) {
        break;  // fewer threads: the pieces left run on the others
      }
    }
    run(0);
    for (std::thread& t : helpers) t.join();
    if (!chunk->empty()) commit(0, chunk->size());
    return !source.failed();
  }
  // The calling thread writes the previous chunk's results and reads the next chunk while
  // `threads` threads parse this one.
  WorkerPool pool(threads, run);
  bool pending = false;  // the other buffer's pieces are parsed, not yet committed
  for (;;) {
    cut_pieces(source.bytes(current, whole), piece_bytes, pieces_max, pieces[current]);
    chunk = &pieces[current];
    base = static_cast<std::size_t>(current) * pieces_max;
    const bool last = source.at_end();
    next = 0;
    if (pool.size() == 0) {
      run(0);
    } else {
      pool.start();
    }
    try {
      const int previous = 1 - current;
      if (pending) commit(static_cast<std::size_t>(previous) * pieces_max, pieces[previous].size());
      pending = false;
      if (!last) {
        source.carry(current, whole);
        whole = source.fill(1 - current);
      }
    } catch (...) {
      pool.wait();
      throw;
    }
    pool.wait();
    if (last) {
      if (!chunk->empty()) commit(base, chunk->size());
      break;
    }
    pending = true;
    current = 1 - current;
  }
  return !source.failed();
}

}  // namespace balcal::app::csv
