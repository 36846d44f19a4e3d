// contact_phases.cpp — fast layer: the particle contacts' phases around the sweeps
// (sim/particle_contacts.h) on the thread pool: colour()'s first pass and its counting sort
// by (tile, colour), the level schedule of the shock propagation, the impulse store and the
// runs of stored impulses. Each writes the same outputs, bit for bit, as its reference in
// particle_contacts.cpp (which PARTSIM_REFERENCE=1 selects), on any thread count; why is
// said at each. Only the greedy colouring stays one pass in detection order (each contact's
// colour depends on all earlier contacts of its bodies), over an array of the contacts'
// bodies (8 bytes a contact) instead of the 136-byte detection records. They run on two
// threads or more (fastPhases() in particle_contacts.cpp); on one, the reference is cheaper.
// Two ways to share the work without locks or atomic read-modify-writes:
//  - fixed chunks (detection chunks, or fixed runs of contacts) each counting its own
//    histogram, whose prefix sums give every chunk its own positions in a counting sort: the
//    positions a sequential scatter in chunk order would give;
//  - the sweeps' tiles (as ParticleContacts::eachColour): tiles of one parity share no body,
//    and a body is one particle, so per-body or per-particle counters are updated by one
//    tile at a time.
#include <algorithm>
#include <atomic>
#include <bit>
#include <utility>

#include "core/parallel.h"
#include "sim/particle_contacts.h"
#include "sim/particle_system.h"

namespace partsim {
namespace {

constexpr std::size_t kGrainFill = 1 << 15;               // elements per part of a fill or copy
constexpr std::size_t kScanBlock = 1 << 16;               // elements per block of a prefix sum
constexpr std::size_t kFrontierBlock = 1024;              // bodies per block of a search frontier
constexpr std::size_t kSortChunk = 16384;                 // contacts per chunk of the groups' sort
constexpr std::size_t kSortTable = std::size_t{1} << 22;  // chunks × groups, at most

// v = n copies of value, filled in parallel.
template <class T>
void fill(std::vector<T>& v, std::size_t n, T value) {
  v.resize(n);
  parallel::forRange(n, kGrainFill, [&](std::size_t b, std::size_t e) {
    std::fill(v.data() + b, v.data() + e, value);
  });
}

// a[k] = a[0] + ... + a[k] for k < n: block sums in parallel, their prefix, then each block's
// own prefix from its offset. Integer sums, so the same values as the one-pass loop.
template <class T>
void inclusiveScan(T* a, std::size_t n) {
  const std::size_t blocks = (n + kScanBlock - 1) / kScanBlock;
  if (blocks <= 1) {
    for (std::size_t k = 1; k < n; ++k) a[k] += a[k - 1];
    return;
  }
  std::vector<T> offset(blocks);
  parallel::forRange(blocks, 1, [&](std::size_t cb, std::size_t ce) {
    for (std::size_t c = cb; c < ce; ++c) {
      T s = 0;
      for (std::size_t k = c * kScanBlock; k < std::min(n, (c + 1) * kScanBlock); ++k) s += a[k];
      offset[c] = s;
    }
  });
  T total = 0;
  for (T& o : offset) total += std::exchange(o, total);
  parallel::forRange(blocks, 1, [&](std::size_t cb, std::size_t ce) {
    for (std::size_t c = cb; c < ce; ++c) {
      T acc = offset[c];
      for (std::size_t k = c * kScanBlock; k < std::min(n, (c + 1) * kScanBlock); ++k)
        a[k] = acc += a[k];
    }
  });
}

// fn(q) for every contact q of the sweeps' tiles (tileStart), the even tiles in parallel,
// then the odd ones, as ParticleContacts::eachColour: tiles of one parity share no body.
template <class Fn>
void eachTile(const std::vector<std::size_t>& tileStart, Fn&& fn) {
  const std::size_t tiles = tileStart.size() - 1;
  for (std::size_t parity = 0; parity < 2; ++parity)
    parallel::forRange((tiles + 1 - parity) / 2, 1, [&](std::size_t tb, std::size_t te) {
      for (std::size_t t = 2 * tb + parity; t < 2 * te + parity; t += 2)
        for (std::size_t q = tileStart[t]; q < tileStart[t + 1]; ++q) fn(q);
    });
}

}  // namespace

// --- colour() ------------------------------------------------------------------------------

// A detection chunk's span of bodies (chooseTiles()) and its contacts' bodies (chunkEnds_),
// for colour(): called by the detection for each chunk as soon as it is found (its records
// still in cache), else by colourInChunks().
void ParticleContacts::summariseChunk(std::size_t chunk) {
  std::uint32_t lo = ~std::uint32_t{0}, hi = 0;
  std::vector<std::array<std::uint32_t, 2>>& ends = chunkEnds_[chunk];
  ends.clear();
  for (const Found& f : chunkContacts_[chunk]) {
    const Contact& ct = f.c;
    const bool pair = !isStatic(ct.i);
    lo = std::min(lo, pair ? std::min(ct.i, ct.j) : ct.j);
    hi = std::max(hi, std::max(pair ? ct.i : 0, ct.j));
    ends.push_back({ct.i, ct.j});
  }
  chunkLo_[chunk] = lo;
  chunkHi_[chunk] = hi;
}

// colour()'s first pass: each chunk's first contact (a prefix sum over the chunks) and its
// summary (summariseChunk(), in parallel, unless the detection made it), then the greedy
// colouring in detection order over the chunks' bodies: the reference's arithmetic on the same
// masks in the same order, so the same colours. inContact_ and the collider counts are left
// to sortInChunks().
void ParticleContacts::colourInChunks() {
  const std::size_t chunks = chunkContacts_.size();
  chunkFirst_.resize(chunks + 1);
  chunkFirst_[0] = 0;
  for (std::size_t c = 0; c < chunks; ++c)
    chunkFirst_[c + 1] = chunkFirst_[c] + chunkContacts_[c].size();
  colours_.resize(chunkFirst_[chunks]);
  if (!chunksSummarised_) {
    chunkEnds_.resize(chunks);
    chunkLo_.resize(chunks);
    chunkHi_.resize(chunks);
    parallel::forRange(chunks, 1, [&](std::size_t cb, std::size_t ce) {
      for (std::size_t c = cb; c < ce; ++c) summariseChunk(c);
    });
  }
  chunksSummarised_ = false;
  fill(colourMask_, bodies_.size(), std::uint64_t{0});
  std::uint8_t* colour = colours_.data();
  for (std::size_t c = 0; c < chunks; ++c)
    for (const auto& [i, j] : chunkEnds_[c])
      *colour++ = static_cast<std::uint8_t>(takeColour(i, j));
}

// The counting sort by key (tile, colour), a chunk at a time: each chunk counts its contacts
// per colour; key (t, k) holds tile t's chunks' contacts of colour k in chunk order, each
// chunk's in detection order, which is where the reference's one scatter in detection order
// puts them. So chunk c's first position for colour k is the key's start plus the counts of
// the tile's chunks before c, and the chunks scatter in parallel.
void ParticleContacts::sortInChunks(std::size_t tileChunks, std::size_t tiles) {
  constexpr std::size_t kKeys = kColours + 1;
  const std::size_t chunks = chunkContacts_.size(), m = colours_.size();
  chunkKeys_.resize(chunks * kKeys);
  parallel::forRange(chunks, 1, [&](std::size_t cb, std::size_t ce) {
    for (std::size_t chunk = cb; chunk < ce; ++chunk) {
      std::size_t* count = &chunkKeys_[chunk * kKeys];
      std::fill(count, count + kKeys, 0);
      for (std::size_t q = chunkFirst_[chunk]; q < chunkFirst_[chunk + 1]; ++q)
        ++count[colours_[q]];
    }
  });
  std::vector<std::size_t>& start = keyStart_;
  start.resize(tiles * kKeys + 1);
  std::size_t at = 0;
  for (std::size_t t = 0; t < tiles; ++t)
    for (std::size_t k = 0; k < kKeys; ++k) {
      start[t * kKeys + k] = at;
      for (std::size_t chunk = t * tileChunks; chunk < std::min(chunks, (t + 1) * tileChunks);
           ++chunk)
        at += std::exchange(chunkKeys_[chunk * kKeys + k], at);
    }
  start[tiles * kKeys] = at;  // = m
  tileStart_.resize(tiles + 1);
  for (std::size_t t = 0; t <= tiles; ++t) tileStart_[t] = start[t * kKeys];
  contacts_.resize(m);
  info_.resize(m);
  ends_.resize(m);
  // The scatter, which also marks the bodies in contact (chunks share bodies: the same byte 1
  // may be stored from two threads) and counts each collider's contacts (integer sums).
  fill(inContact_, bodies_.size(), std::uint8_t{0});
  using Counts = std::vector<long long>;
  staticCounts_ = parallel::reduceExact(
      chunks, 1, Counts(statics_.size(), 0),
      [&](std::size_t cb, std::size_t ce) {
        Counts counts(statics_.size(), 0);
        for (std::size_t chunk = cb; chunk < ce; ++chunk) {
          std::size_t* next = &chunkKeys_[chunk * kKeys];
          const std::uint8_t* colour = &colours_[chunkFirst_[chunk]];
          for (const Found& f : chunkContacts_[chunk]) {
            const std::size_t q = next[*colour++]++;
            contacts_[q] = f.c;
            info_[q] = f.info;
            ends_[q] = {f.c.i, f.c.j};
            std::atomic_ref<std::uint8_t>(inContact_[f.c.j]).store(1, std::memory_order_relaxed);
            if (!isStatic(f.c.i))
              std::atomic_ref<std::uint8_t>(inContact_[f.c.i]).store(1, std::memory_order_relaxed);
            else
              ++counts[f.c.i - kStatic];
          }
        }
        return counts;
      },
      [](Counts a, const Counts& b) {
        for (std::size_t s = 0; s < a.size(); ++s) a[s] += b[s];
        return a;
      });
  // What the reference's scatter leaves in start: each key's end, the next key's start.
  for (std::size_t key = 0; key < tiles * kKeys; ++key) start[key] = start[key + 1];
}

// --- the level schedule --------------------------------------------------------------------

// The reference's schedule (scheduleLevels()) from parallel pieces:
//  1. the contact graph's adjacency: degrees counted and lists filled tile by tile (tiles of
//     one parity share no body); a body's list may hold its neighbours in another order than
//     the reference's, which only the search reads;
//  2. the levels, by a level-synchronous breadth-first search: a body's level is its
//     distance in the contact graph from the bodies touching a collider, unique whatever
//     order the frontier is visited in. Bodies of one frontier may find the same new body;
//     each then stores the same level (and the body enters the next frontier twice, which
//     changes nothing);
//  3. each contact's group and frozen side (per contact), and the stable counting sort by
//     group, chunk by chunk of contacts: the reference's positions (see sortInChunks());
//  4. the colouring of each group: a group's masks start cleared and are cleared after it,
//     so groups are coloured independently; group g holds bodies of levels g − 1 and g only
//     (the levels of touching bodies differ by at most one), the unconnected group bodies of
//     no level, so groups g and g + 2 share no body: the even groups in parallel, then the
//     odd ones, each in the reference's order;
//  5. each group's ranges and order, from the groups' counts' prefix sums.
void ParticleContacts::scheduleLevelsInParallel() {
  adjacencyInParallel();
  const std::uint32_t levels = levelsInParallel();
  const std::size_t groups = static_cast<std::size_t>(levels) + 1;
  sortGroupsInParallel(levels);
  colourGroupsInParallel(groups);
  orderGroupsInParallel(groups);
}

// 1. The contact graph's adjacency, tile by tile.
void ParticleContacts::adjacencyInParallel() {
  const std::size_t nb = bodies_.size();
  fill(adjStart_, nb + 1, std::uint32_t{0});
  eachTile(tileStart_, [&](std::size_t q) {
    const auto [i, j] = ends_[q];
    if (!isStatic(i)) {
      ++adjStart_[i + 1];
      ++adjStart_[j + 1];
    }
  });
  inclusiveScan(adjStart_.data(), nb + 1);
  adj_.resize(adjStart_[nb]);
  queue_.resize(nb);  // the fill positions first
  parallel::forRange(nb, kGrainFill, [&](std::size_t b, std::size_t e) {
    std::copy(adjStart_.begin() + static_cast<std::ptrdiff_t>(b),
              adjStart_.begin() + static_cast<std::ptrdiff_t>(e),
              queue_.begin() + static_cast<std::ptrdiff_t>(b));
  });
  eachTile(tileStart_, [&](std::size_t q) {
    const auto [i, j] = ends_[q];
    if (!isStatic(i)) {
      adj_[queue_[i]++] = j;
      adj_[queue_[j]++] = i;
    }
  });
}

// 2. The levels; returns how many (the highest + 1, 0 if no body touches a collider).
std::uint32_t ParticleContacts::levelsInParallel() {
  constexpr std::uint32_t kNone = ~std::uint32_t{0};
  const std::size_t nb = bodies_.size();
  // 2. Levels: level 0 the bodies touching a collider, then frontier by frontier; queue_
  // holds the frontiers one after another, each found block by block of the one before.
  fill(level_, nb, kNone);
  eachTile(tileStart_, [&](std::size_t q) {
    if (isStatic(ends_[q][0])) level_[ends_[q][1]] = 0;
  });
  queue_.clear();
  const auto collect = [&](std::size_t n, auto&& visit) {
    const std::size_t blocks = (n + kFrontierBlock - 1) / kFrontierBlock;
    if (frontier_.size() < blocks) frontier_.resize(blocks);
    parallel::forRange(blocks, 1, [&](std::size_t cb, std::size_t ce) {
      for (std::size_t c = cb; c < ce; ++c) {
        frontier_[c].clear();
        for (std::size_t k = c * kFrontierBlock; k < std::min(n, (c + 1) * kFrontierBlock); ++k)
          visit(k, frontier_[c]);
      }
    });
    for (std::size_t c = 0; c < blocks; ++c)
      queue_.insert(queue_.end(), frontier_[c].begin(), frontier_[c].end());
  };
  collect(nb, [&](std::size_t k, std::vector<std::uint32_t>& out) {
    if (level_[k] == 0) out.push_back(static_cast<std::uint32_t>(k));
  });
  for (std::size_t begin = 0, level = 1; begin < queue_.size(); ++level) {
    const std::size_t end = queue_.size();
    const auto next = static_cast<std::uint32_t>(level);
    collect(end - begin, [&](std::size_t k, std::vector<std::uint32_t>& out) {
      const std::uint32_t body = queue_[begin + k];
      for (std::uint32_t a = adjStart_[body]; a < adjStart_[body + 1]; ++a) {
        std::atomic_ref<std::uint32_t> l(level_[adj_[a]]);
        if (l.load(std::memory_order_relaxed) != kNone) continue;
        l.store(next, std::memory_order_relaxed);
        out.push_back(adj_[a]);
      }
    });
    begin = end;
  }
  return queue_.empty() ? 0 : level_[queue_.back()] + 1;
}

// 3. Each contact's group and frozen side, and the counting sort by group.
void ParticleContacts::sortGroupsInParallel(std::uint32_t levels) {
  const std::size_t m = contacts_.size();
  const std::size_t groups = static_cast<std::size_t>(levels) + 1;
  const std::size_t sortChunks =
      std::max<std::size_t>(1, std::min((m + kSortChunk - 1) / kSortChunk, kSortTable / groups));
  const std::size_t chunkSize = (m + sortChunks - 1) / std::max<std::size_t>(1, sortChunks);
  projGroup_.resize(m);
  frozen_.resize(m);
  chunkKeys_.resize(sortChunks * groups);
  parallel::forRange(sortChunks, 1, [&](std::size_t cb, std::size_t ce) {
    for (std::size_t chunk = cb; chunk < ce; ++chunk) {
      std::size_t* count = &chunkKeys_[chunk * groups];
      std::fill(count, count + groups, 0);
      for (std::size_t k = chunk * chunkSize; k < std::min(m, (chunk + 1) * chunkSize); ++k)
        ++count[classify(k, levels)];
    }
  });
  std::vector<std::size_t>& groupStart = groupStart_;
  groupStart.resize(groups + 1);
  std::size_t at = 0;
  for (std::size_t g = 0; g < groups; ++g) {
    groupStart[g] = at;
    for (std::size_t chunk = 0; chunk < sortChunks; ++chunk)
      at += std::exchange(chunkKeys_[chunk * groups + g], at);
  }
  groupStart[groups] = at;  // = m
  byGroup_.resize(m);
  groupEnds_.resize(m);
  parallel::forRange(sortChunks, 1, [&](std::size_t cb, std::size_t ce) {
    for (std::size_t chunk = cb; chunk < ce; ++chunk) {
      std::size_t* next = &chunkKeys_[chunk * groups];
      for (std::size_t k = chunk * chunkSize; k < std::min(m, (chunk + 1) * chunkSize); ++k) {
        const std::size_t q = next[projGroup_[k] & kGroupMask]++;
        byGroup_[q] = static_cast<std::uint32_t>(k);
        groupEnds_[q] = ends_[k];
      }
    }
  });
}

// 4. Colour the groups, the even ones in parallel, then the odd ones.
void ParticleContacts::colourGroupsInParallel(std::size_t groups) {
  const std::size_t nb = bodies_.size();
  const std::vector<std::size_t>& groupStart = groupStart_;
  fill(colourMask_, nb, std::uint64_t{0});
  groupKept_.resize(groups + 1);
  groupRanges_.resize(groups + 1);
  for (std::size_t parity = 0; parity < 2; ++parity)
    parallel::forRange((groups + 1 - parity) / 2, 1, [&](std::size_t gb, std::size_t ge) {
      for (std::size_t g = 2 * gb + parity; g < 2 * ge + parity; g += 2) {
        std::size_t counts[kColours + 1] = {};
        for (std::size_t q = groupStart[g]; q < groupStart[g + 1]; ++q) {
          const int k = takeColour(groupEnds_[q][0], groupEnds_[q][1]);
          colours_[q] = static_cast<std::uint8_t>(k);  // indexed by schedule position
          counts[k] += projGroup_[byGroup_[q]] >> 31;
        }
        for (std::size_t q = groupStart[g]; q < groupStart[g + 1]; ++q) {
          const auto [i, j] = groupEnds_[q];
          colourMask_[j] = 0;
          if (!isStatic(i)) colourMask_[i] = 0;
        }
        groupKept_[g + 1] = groupRanges_[g + 1] = 0;
        for (const std::size_t c : counts) {
          groupKept_[g + 1] += c;
          groupRanges_[g + 1] += c > 0;
        }
      }
    });
}

// 5. The groups' first positions in projOrder_ and projRanges_, then each group's.
void ParticleContacts::orderGroupsInParallel(std::size_t groups) {
  const std::vector<std::size_t>& groupStart = groupStart_;
  groupKept_[0] = groupRanges_[0] = 0;
  for (std::size_t g = 0; g < groups; ++g) {
    groupKept_[g + 1] += groupKept_[g];
    groupRanges_[g + 1] += groupRanges_[g];
  }
  projOrder_.resize(groupKept_[groups]);
  projRanges_.resize(groupRanges_[groups]);
  parallel::forRange(groups, 1, [&](std::size_t gb, std::size_t ge) {
    for (std::size_t g = gb; g < ge; ++g) {
      const std::size_t b = groupStart[g], e = groupStart[g + 1];
      std::size_t counts[kColours + 1] = {};
      for (std::size_t q = b; q < e; ++q) counts[colours_[q]] += projGroup_[byGroup_[q]] >> 31;
      std::size_t next[kColours + 1], out = groupKept_[g], range = groupRanges_[g];
      for (int k = 0; k <= kColours; ++k) {
        next[k] = out;
        if (counts[k] > 0) projRanges_[range++] = {out, out + counts[k], k < kColours};
        out += counts[k];
      }
      for (std::size_t q = b; q < e; ++q)
        if (projGroup_[byGroup_[q]] >> 31) projOrder_[next[colours_[q]]++] = byGroup_[q];
    }
  });
}

// --- the impulse store ---------------------------------------------------------------------

// The reference's counting sort by the particle of id a (info_.low), its counts and its
// scatter tile by tile (a body is one particle, so tiles of one parity share no particle),
// then each particle's run sorted by b in parallel. The scatter leaves a run's impulses in
// another order than the reference's, but (a, b) is unique, so the sort by b gives the same
// sequence: the same bytes.
void ParticleContacts::storeImpulsesInParallel(ParticleSystem& ps) {
  const std::size_t n = ps.count();
  fill(storeCount_, n + 1, std::uint32_t{0});
  eachTile(tileStart_, [&](std::size_t q) {
    if (contacts_[q].lambdaN > 0.0) ++storeCount_[info_[q].low + 1];
  });
  inclusiveScan(storeCount_.data(), n + 1);
  auto& out = ps.contactImpulses;
  out.resize(storeCount_[n]);
  eachTile(tileStart_, [&](std::size_t q) {
    if (contacts_[q].lambdaN > 0.0) storeImpulse(q, out[storeCount_[info_[q].low]++]);
  });
  // storeCount_[i] is now the end of particle i's run, which starts at storeCount_[i − 1].
  parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t ib, std::size_t ie) {
    for (std::size_t i = ib; i < ie; ++i) {
      const std::size_t b = i == 0 ? 0 : storeCount_[i - 1], e = storeCount_[i];
      if (e - b > 1) sortByB(out, b, e);
    }
  });
}

// The reference's merge of the particles (in increasing id order) with the stored impulses
// (sorted by a), a range of particles at a time: at particle i the merge stands at the first
// stored impulse of a >= id[i] (it has passed those of every smaller id), which a binary
// search finds for the range's first particle.
void ParticleContacts::findRunsInParallel(const ParticleSystem& ps) {
  const auto& stored = ps.contactImpulses;
  const std::size_t n = ps.count();
  runStart_.resize(n);
  runEnd_.resize(n);
  parallel::forRange(n, parallel::kGrainParticles, [&](std::size_t b, std::size_t e) {
    std::size_t q = static_cast<std::size_t>(
        std::lower_bound(stored.begin(), stored.end(), ps.id[b],
                         [](const auto& s, std::uint64_t id) { return s.a < id; }) -
        stored.begin());
    for (std::size_t i = b; i < e; ++i) {
      while (q < stored.size() && stored[q].a < ps.id[i]) ++q;
      runStart_[i] = static_cast<std::uint32_t>(q);
      while (q < stored.size() && stored[q].a == ps.id[i]) ++q;
      runEnd_[i] = static_cast<std::uint32_t>(q);
    }
  });
}

}  // namespace partsim
