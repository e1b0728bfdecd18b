// NANOFLANN_FIRST_MATCH: equal distances resolve to the lowest index, like the brute-force oracle.
#define NANOFLANN_FIRST_MATCH
#include "loss/nn.hpp"

#include <nanoflann.hpp>

#include <algorithm>
#include <functional>
#include <limits>

#include <ATen/Parallel.h>

namespace motionlab::loss {

namespace {

struct Cloud {
  std::vector<double> xyz;
  std::size_t kdtree_get_point_count() const { return xyz.size() / 3; }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return xyz[3 * i + d]; }
  template <class B>
  bool kdtree_get_bbox(B&) const {
    return false;
  }
};

using Tree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, Cloud, double>, Cloud, 3,
                                                 std::size_t>;

// Queries per task. The work runs on LibTorch's own intra-op pool (at::parallel_for): a second pool of
// our own would fight the OpenMP workers that LibTorch keeps spinning between its small ops.
constexpr std::int64_t kGrain = 1024;

template <class F>
void for_chunks(std::size_t m, int threads, const F& f) {
  if (threads <= 1 || m <= std::size_t(kGrain)) {
    f(std::size_t(0), m);
    return;
  }
  at::parallel_for(0, std::int64_t(m), kGrain,
                   [&](std::int64_t b, std::int64_t e) { f(std::size_t(b), std::size_t(e)); });
}

}  // namespace

struct PointIndex::Impl {
  Cloud cloud;
  std::unique_ptr<Tree> tree;
};

PointIndex::PointIndex(const float* xyz, std::size_t n) : impl_(std::make_unique<Impl>()), n_(n) {
  impl_->cloud.xyz.assign(xyz, xyz + 3 * n);
  if (n > 0) {
    impl_->tree = std::make_unique<Tree>(3, impl_->cloud, nanoflann::KDTreeSingleIndexAdaptorParams(20));
  }
}

PointIndex::~PointIndex() = default;
PointIndex::PointIndex(PointIndex&&) noexcept = default;
PointIndex& PointIndex::operator=(PointIndex&&) noexcept = default;

void PointIndex::nearest(const float* q, std::size_t m, std::int64_t* out_index, double* out_d2,
                         int threads) const {
  if (n_ == 0) {
    for (std::size_t i = 0; i < m; ++i) {
      out_index[i] = -1;
      if (out_d2) out_d2[i] = std::numeric_limits<double>::infinity();
    }
    return;
  }
  for_chunks(m, threads, [&](std::size_t b, std::size_t e) {
    nanoflann::SearchParams params(32, 0.0f, false);
    for (std::size_t i = b; i < e; ++i) {
      const double query[3] = {q[3 * i], q[3 * i + 1], q[3 * i + 2]};
      std::size_t idx = 0;
      double d2 = std::numeric_limits<double>::infinity();
      nanoflann::KNNResultSet<double, std::size_t> rs(1);
      rs.init(&idx, &d2);
      impl_->tree->findNeighbors(rs, query, params);
      out_index[i] = std::int64_t(idx);
      if (out_d2) out_d2[i] = d2;
    }
  });
}

void PointIndex::knn(const float* q, std::size_t m, int k, std::int64_t* out_index, double* out_d2,
                     int threads) const {
  const std::size_t kk = std::size_t(std::max(0, k));
  const std::size_t have = std::min(kk, n_);
  for_chunks(m, threads, [&](std::size_t b, std::size_t e) {
    std::vector<std::size_t> idx(std::max<std::size_t>(1, have));
    std::vector<double> d2(std::max<std::size_t>(1, have));
    nanoflann::SearchParams params(32, 0.0f, true);
    for (std::size_t i = b; i < e; ++i) {
      std::size_t found = 0;
      if (have > 0) {
        const double query[3] = {q[3 * i], q[3 * i + 1], q[3 * i + 2]};
        nanoflann::KNNResultSet<double, std::size_t> rs(have);
        rs.init(idx.data(), d2.data());
        impl_->tree->findNeighbors(rs, query, params);
        found = rs.size();
      }
      for (std::size_t j = 0; j < kk; ++j) {
        out_index[i * kk + j] = j < found ? std::int64_t(idx[j]) : -1;
        if (out_d2) out_d2[i * kk + j] = j < found ? d2[j] : std::numeric_limits<double>::infinity();
      }
    }
  });
}

namespace {

struct Task {
  double cost;
  std::function<void()> run;
};

// Longest-processing-time-first assignment of tasks to lanes, then one lane per thread.
void run_balanced(std::vector<Task>& tasks, int threads) {
  if (tasks.empty()) return;
  const int lanes = std::max(1, std::min<int>(threads, int(tasks.size())));
  if (lanes == 1) {
    for (auto& t : tasks) t.run();
    return;
  }
  std::sort(tasks.begin(), tasks.end(), [](const Task& a, const Task& b) { return a.cost > b.cost; });
  std::vector<std::vector<std::size_t>> lane(static_cast<std::size_t>(lanes));
  std::vector<double> load(static_cast<std::size_t>(lanes), 0.0);
  for (std::size_t i = 0; i < tasks.size(); ++i) {
    const std::size_t l = std::size_t(std::min_element(load.begin(), load.end()) - load.begin());
    lane[l].push_back(i);
    load[l] += tasks[i].cost;
  }
  at::parallel_for(0, lanes, 1, [&](std::int64_t b, std::int64_t e) {
    for (std::int64_t l = b; l < e; ++l)
      for (std::size_t i : lane[std::size_t(l)]) tasks[i].run();
  });
}

// Relative costs measured on this machine: building costs about 0.3 of a nearest query per point, a kNN
// query about 3.5 nearest queries at k = 9.
constexpr double kBuildCost = 0.3, kQueryCost = 1.0, kKnnCostPerK = 0.4;
constexpr std::size_t kChunk = 1024;

}  // namespace

int NeighbourJobs::add_index(const float* xyz, std::size_t n) {
  sources_.push_back({xyz, n});
  indices_.emplace_back();
  return int(sources_.size() - 1);
}

void NeighbourJobs::add_nearest(int index, const float* q, std::size_t m, std::int64_t* out) {
  queries_.push_back({index, q, m, 0, out, nullptr});
}

void NeighbourJobs::add_knn(int index, const float* q, std::size_t m, int k, std::int64_t* out, double* d2) {
  queries_.push_back({index, q, m, k, out, d2});
}

void NeighbourJobs::run(int threads) {
  std::vector<Task> build;
  for (std::size_t i = 0; i < sources_.size(); ++i) {
    if (indices_[i]) continue;
    build.push_back({kBuildCost * double(sources_[i].n), [this, i] {
                       indices_[i] = std::make_unique<PointIndex>(sources_[i].xyz, sources_[i].n);
                     }});
  }
  run_balanced(build, threads);
  std::vector<Task> query;
  for (const Query& qj : queries_) {
    const PointIndex* ix = indices_[std::size_t(qj.index)].get();
    const double per = qj.k == 0 ? kQueryCost : kKnnCostPerK * qj.k;
    for (std::size_t b = 0; b < qj.m; b += kChunk) {
      const std::size_t e = std::min(qj.m, b + kChunk);
      query.push_back({per * double(e - b), [ix, qj, b, e] {
                         if (qj.k == 0) {
                           ix->nearest(qj.q + 3 * b, e - b, qj.out + b, nullptr, 1);
                         } else {
                           const std::size_t k = std::size_t(qj.k);
                           ix->knn(qj.q + 3 * b, e - b, qj.k, qj.out + b * k, qj.d2 ? qj.d2 + b * k : nullptr, 1);
                         }
                       }});
    }
  }
  run_balanced(query, threads);
  queries_.clear();
}

void nearest_brute_force(const float* p, std::size_t n, const float* q, std::size_t m, std::int64_t* out_index,
                         double* out_d2) {
  for (std::size_t i = 0; i < m; ++i) {
    std::int64_t best = -1;
    double best_d = std::numeric_limits<double>::infinity();
    for (std::size_t j = 0; j < n; ++j) {
      double d = 0;
      for (int k = 0; k < 3; ++k) {
        const double diff = double(q[3 * i + k]) - double(p[3 * j + k]);
        d += diff * diff;
      }
      if (d < best_d) {
        best_d = d;
        best = std::int64_t(j);
      }
    }
    out_index[i] = best;
    if (out_d2) out_d2[i] = best_d;
  }
}

}  // namespace motionlab::loss
