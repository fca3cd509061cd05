// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
/// \file spread.hpp
/// The processes a run's shapes are spread over. `coseg-mpi` runs one
/// process per MPI rank and installs a spread of its ranks; the plain tool
/// and the library have one process, which owns every shape.
///
/// Each shape has an owner (shapeOwners): the process that computes its
/// per-shape work (descriptors, patches, each refinement pass's graph cut).
/// The others receive the results by `share`, so that every process holds
/// the same data in the same order after it, and the set-wide stages give
/// the same bytes at any process count (docs/mpi.md).
#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>
#include <tbb/parallel_for.h>

namespace coseg {

struct DualGraph;

class ShapeSpread {
 public:
  virtual ~ShapeSpread() = default;
  /// This process, in [0, ranks()).
  virtual int rank() const { return 0; }
  virtual int ranks() const { return 1; }
  /// Collective (every process calls it with the same `owners`): on entry
  /// `perShape[s]` holds shape s's bytes where `owners[s]` is this process;
  /// on return every entry holds the bytes its owner gave.
  virtual void share(const std::vector<int>& owners, std::vector<std::string>& perShape) const;
  /// Collective (every process calls it with the same `owners` and
  /// `readers`): on entry `items[i]` holds item i's bytes where `owners[i]`
  /// is this process; on return so does every item whose reader
  /// (`readers[i]`) is this process. The others' entries are unspecified.
  virtual void deliver(const std::vector<int>& owners, const std::vector<int>& readers,
                       std::vector<std::string>& items) const;
  /// Collective: returns once every process has called it.
  virtual void barrier() const {}
};

/// Names what the shares that follow carry ("labels", "cluster models"),
/// for the counts of coseg-mpi's --rank-stats; the name before it comes
/// back when it ends. Shares run on one thread, outside parallel loops.
class ShareTopic {
 public:
  explicit ShareTopic(const char* name);
  ~ShareTopic();
  ShareTopic(const ShareTopic&) = delete;
  ShareTopic& operator=(const ShareTopic&) = delete;
  /// The innermost topic in force ("other" outside any).
  static const char* current();

 private:
  const char* previous_;
};

/// The spread in force: the one installed, or the single process.
const ShapeSpread& shapeSpread();
/// The single process, whatever is installed: for work that one process
/// does alone (coseg apply's shapes, each labeled where it is read).
const ShapeSpread& singleProcess();
/// Installs `spread` for the whole process (nullptr: the single process
/// again). Call it before any run, from one thread.
void installShapeSpread(const ShapeSpread* spread);

/// Per shape, its owner among `ranks` processes, balanced by faces: the
/// shapes by face count, largest first (ties by index), each to the process
/// with the fewest faces so far (ties: the lowest rank). Deterministic.
std::vector<int> shapeOwners(const std::vector<std::int64_t>& faces, int ranks);
/// shapeOwners of the shapes whose (non-null) dual graphs these are, by
/// their node counts: the owners every stage gives the same shapes.
std::vector<int> graphOwners(const std::vector<const DualGraph*>& graphs, int ranks);

/// Per item of `count` (a cluster, a candidate), its owner among `ranks`
/// processes: item i to rank i mod ranks.
std::vector<int> itemOwners(int count, int ranks);

/// For work per item j of `count` (a cluster: itemOwners) over the shapes:
/// item j * n + s of `items` (n = shapeOwners.size()) holds what shape s's
/// owner made for j, and goes to j's process alone (ShapeSpread::deliver).
/// Collective.
void deliverToItemOwners(const ShapeSpread& spread, const std::vector<int>& shapeOwners, int count,
                         std::vector<std::string>& items);

/// Raw bytes of plain values and Eigen arrays, for `share`.
namespace bytes {

template <class T>
void put(std::string& out, const T& value) {
  static_assert(std::is_trivially_copyable_v<T>);
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

template <class Matrix>
void putMatrix(std::string& out, const Matrix& m) {
  put<std::int64_t>(out, m.rows());
  put<std::int64_t>(out, m.cols());
  out.append(reinterpret_cast<const char*>(m.data()), sizeof(typename Matrix::Scalar) * m.size());
}

inline void putString(std::string& out, const std::string& s) {
  put<std::int64_t>(out, static_cast<std::int64_t>(s.size()));
  out += s;
}

/// An unsigned value in 7-bit groups, low first (1 byte below 128).
void putVarint(std::string& out, std::uint64_t value);
/// Small integers (labels, components) as runs of equal values: the size,
/// then each run's value (zigzag) and length, as varints.
void putRuns(std::string& out, const Eigen::VectorXi& values);

/// Reads back what `put*` wrote, in the same order. \throw InvalidInput
/// when the bytes run out.
class Reader {
 public:
  explicit Reader(const std::string& in) : in_(in) {}
  template <class T>
  T get() {
    static_assert(std::is_trivially_copyable_v<T>);
    T value;
    std::memcpy(&value, take(sizeof(T)), sizeof(T));
    return value;
  }
  template <class Matrix>
  Matrix getMatrix() {
    const auto rows = get<std::int64_t>(), cols = get<std::int64_t>();
    Matrix m(rows, cols);
    const size_t size = sizeof(typename Matrix::Scalar) * static_cast<size_t>(rows * cols);
    const char* from = take(size);
    if (size > 0) std::memcpy(m.data(), from, size);
    return m;
  }
  std::string getString() {
    const auto size = static_cast<size_t>(get<std::int64_t>());
    return std::string(take(size), size);
  }
  std::uint64_t getVarint();
  Eigen::VectorXi getRuns();

 private:
  const char* take(size_t size);
  const std::string& in_;
  size_t at_ = 0;
};

}  // namespace bytes

/// Runs `work(i)`, in parallel, for the items i (0 <= i < owners.size())
/// that this process of `spread` owns; then, with several processes, every result
/// reaches every process: `put(i, bytes)` appends item i's result on its
/// owner, `get(i, reader)` reads it back on the others. With one process,
/// a parallel loop over every item.
template <class Work, class Put, class Get>
void runOwned(const ShapeSpread& spread, const std::vector<int>& owners, const Work& work, const Put& put,
              const Get& get) {
  const int rank = spread.rank();
  tbb::parallel_for(size_t(0), owners.size(), [&](size_t i) {
    if (owners[i] == rank) work(i);
  });
  if (spread.ranks() == 1) return;
  std::vector<std::string> results(owners.size());
  for (size_t i = 0; i < owners.size(); ++i)
    if (owners[i] == rank) put(i, results[i]);
  spread.share(owners, results);
  for (size_t i = 0; i < owners.size(); ++i)
    if (owners[i] != rank) {
      bytes::Reader in(results[i]);
      get(i, in);
    }
}

}  // namespace coseg
