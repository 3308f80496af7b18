#pragma once
/// \file csv_pieces.hpp
/// The app's CSV readers' front end for large files: the rest of a stream read in chunks of whole
/// lines, each chunk cut at line ends into pieces of about piece_bytes that threads parse
/// independently; the caller then takes the pieces' results in file order. The cuts depend on
/// the bytes only, never on the thread count, so a reader whose result depends on how the rows
/// are grouped (a sum) still gives the same bits for any thread count. Memory: one chunk (about
/// pieces_per_chunk · piece_bytes, two of them, more only to hold one longer line whole) plus what
/// the callbacks keep (two chunks' results).

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <string_view>

namespace balcal::app::csv {

struct PieceOptions {
  /// Threads parsing a chunk.
  unsigned threads = 1;
  /// A piece ends at the first line end after this many bytes.
  std::size_t piece_bytes = std::size_t{1} << 16;
  /// Most pieces read at a time.
  std::size_t pieces_per_chunk = 16;
};

/// Parses the piece in result slot `slot` (0 ≤ slot < 2·pieces_per_chunk: two chunks are in
/// flight) on worker `worker` (0 ≤ worker < threads): `text` is whole lines, each ending in '\n'
/// except possibly the stream's last line. Runs on any thread, concurrently with the other
/// pieces; must not throw.
using PieceWork = std::function<void(unsigned worker, std::size_t slot, std::string_view text)>;

/// Takes the results of slots [first, first + count), one chunk, in file order, on the calling
/// thread after their work is done. May throw (the read stops).
using PieceCommit = std::function<void(std::size_t first, std::size_t count)>;

/// Reads `in` from its position to the end, calling work() for every piece of each chunk on up
/// to options.threads threads, then commit() once per chunk, in order. The calling thread commits
/// one chunk and reads the next while the threads parse the one between (a stream of one chunk
/// is parsed with the calling thread's help). Returns false when the stream failed (in.bad())
/// before its end: the lines read whole before the failure were committed, the rest is lost.
[[nodiscard]] bool read_pieces(std::istream& in, const PieceOptions& options, const PieceWork& work,
                               const PieceCommit& commit);

/// Takes the first line of `text` off it and returns it, without its '\n'.
[[nodiscard]] inline std::string_view take_line(std::string_view& text) noexcept {
  const std::size_t end = text.find('\n');
  const std::string_view line = text.substr(0, end);
  text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
  return line;
}

/// The line number a worker gives classify_line() and the row parsers: any but 1 (only line 1
/// may hold a byte-order mark; data lines come after the header). The real number goes into a
/// message only on the calling thread, which parses a bad line again with it.
inline constexpr long worker_line_no = 2;

/// The number of threads worth starting for `requested` (0: the hardware's concurrency).
[[nodiscard]] unsigned reader_threads(unsigned requested) noexcept;

}  // namespace balcal::app::csv
