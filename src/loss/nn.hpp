// Exact nearest-neighbour search in 3-D on nanoflann KD-trees (never an N x M distance matrix: the
// Debian LibTorch BLAS is generic). Coordinates are float32 in, distances are computed in float64, and
// ties go to the lowest index, so results equal a brute-force scan exactly.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace motionlab::loss {

class PointIndex {
 public:
  // `xyz` holds n points as x, y, z float32 triples; the data is copied.
  PointIndex(const float* xyz, std::size_t n);
  ~PointIndex();
  PointIndex(PointIndex&&) noexcept;
  PointIndex& operator=(PointIndex&&) noexcept;

  std::size_t size() const { return n_; }

  // For each of the m queries: index of the nearest point (-1 if the index is empty) and the squared
  // distance. Runs on up to `threads` threads.
  void nearest(const float* queries, std::size_t m, std::int64_t* out_index, double* out_d2, int threads) const;

  // The k nearest (ascending distance, ties by index); rows padded with -1 / +inf when n < k.
  void knn(const float* queries, std::size_t m, int k, std::int64_t* out_index, double* out_d2, int threads) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  std::size_t n_ = 0;
};

// Independent neighbour queries run together on LibTorch's intra-op pool: first every index is built,
// then every query, each phase split into chunks and balanced over the threads by estimated cost. The
// pointers passed in must stay valid until run() returns.
class NeighbourJobs {
 public:
  int add_index(const float* xyz, std::size_t n);  // -> index id
  void add_nearest(int index, const float* queries, std::size_t m, std::int64_t* out_index);
  void add_knn(int index, const float* queries, std::size_t m, int k, std::int64_t* out_index, double* out_d2);
  void run(int threads);
  const PointIndex& index(int id) const { return *indices_[std::size_t(id)]; }

 private:
  struct Source {
    const float* xyz;
    std::size_t n;
  };
  struct Query {
    int index;
    const float* q;
    std::size_t m;
    int k;  // 0 = nearest
    std::int64_t* out;
    double* d2;
  };
  std::vector<Source> sources_;
  std::vector<std::unique_ptr<PointIndex>> indices_;
  std::vector<Query> queries_;
};

// Brute-force reference with the same tie rule (for tests and tiny inputs).
void nearest_brute_force(const float* points, std::size_t n, const float* queries, std::size_t m,
                         std::int64_t* out_index, double* out_d2);

}  // namespace motionlab::loss
