// The search cells both planners deduplicate states by (common.Discretisation): a pose's cell key,
// and the open-addressing map from cell key to the tree node that holds the cell.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace parkzero::core::cells {

struct Discretisation {
    double xy_m = 0.1;
    std::int64_t num_yaw_bins = 628;
    std::int64_t tight_factor = 4;
    bool key_by_gear = true;  // Hybrid A* keys a cell by gear too, MCTS by pose alone
};

// Discretisation.cell_keys for one pose: gear > 0 when key_by_gear, tight for a cut motion's end.
std::int64_t cell_key(const Discretisation& cells, const double* pose, double gear, bool tight);

// Cell key -> tree node, open addressing with linear probing (a search looks a key up once or
// twice per child; only lookups, never iteration order, reach its decisions). A slot holds its
// key and node side by side: a probe reads one cache line.
class CellMap {
public:
    static constexpr std::int64_t kEmpty = -1;  // tree nodes are >= 0

    CellMap() : slots_(kInitial) {}

    // The node holding key, or kEmpty.
    std::int64_t find(std::int64_t key) const {
        for (std::size_t i = slot(key);; i = next(i)) {
            const Slot& e = slots_[i];
            if (e.node == kEmpty || e.key == key) return e.node;
        }
    }

    // key's holder becomes node (node >= 0).
    void set(std::int64_t key, std::int64_t node) { *place(key) = {key, node}; }

    // key held by node unless some node holds it already: whether it was free.
    bool claim(std::int64_t key, std::int64_t node) {
        Slot* e = place(key);
        if (e->node != kEmpty) return false;
        *e = {key, node};
        return true;
    }

private:
    static constexpr std::size_t kInitial = 1024;  // a power of two, as every size after

    struct Slot {
        std::int64_t key = 0, node = kEmpty;
    };

    std::size_t next(std::size_t i) const { return (i + 1) & (slots_.size() - 1); }

    std::size_t slot(std::int64_t key) const {
        // splitmix64's finaliser: the packed keys' low bits alone cluster
        auto z = static_cast<std::uint64_t>(key);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        return static_cast<std::size_t>(z ^ (z >> 31)) & (slots_.size() - 1);
    }

    // key's slot: the one holding it, or the empty one it would take, counted as taken (the
    // caller fills it), the table grown first so that it stays at most half full.
    Slot* place(std::int64_t key) {
        if (2 * (size_ + 1) > slots_.size()) grow();
        std::size_t i = slot(key);
        while (slots_[i].node != kEmpty && slots_[i].key != key) i = next(i);
        if (slots_[i].node == kEmpty) ++size_;
        return &slots_[i];
    }

    void grow() {
        std::vector<Slot> old(2 * slots_.size());
        old.swap(slots_);
        size_ = 0;
        for (const Slot& e : old) {
            if (e.node != kEmpty) set(e.key, e.node);
        }
    }

    std::vector<Slot> slots_;
    std::size_t size_ = 0;
};

}  // namespace parkzero::core::cells
