// Census matcher, the left winner-take-all (included by kernels.inc): its state rows and the
// state of one lane vector, kept in registers across a group of disparities.

constexpr std::uint16_t kNone = 0xffff;

// Disparities handled per pass of the left winner-take-all (its state stays in registers).
constexpr int kGroup = 8;

// The left winner-take-all's state of one row, an entry per lane (per pixel, or per even / odd
// pixel of the pairs); best, index, other, below and above become the row's RowResult.
struct LeftWtaRows {
  std::uint16_t* best;         // best cost so far
  std::uint16_t* index;        // its index p
  std::uint16_t* other;        // min cost over p with |p - index| > 1
  std::uint16_t* best_before;  // min cost over p' <= p - 2
  std::uint16_t* below;        // cost at index - 1
  std::uint16_t* above;        // cost at index + 1
  // The same rows from entry n on (the odd pixels' half of the pairs' rows).
  LeftWtaRows from(std::size_t n) const {
    return {best + n, index + n, other + n, best_before + n, below + n, above + n};
  }
};

// The left winner-take-all of one lane vector, its state in registers across a group.
// The masks say "not a new best" (one compare, and the selects take their operands swapped):
// index <= p - 1 always, so "p >= index + 2" is "not p == index + 1", and p == index + 1 is "the
// previous disparity was a new best".
struct WtaState {
  V b, i, s, q, e0, e2, hp;  // best, index, other, best_before, below, above (LeftWtaRows), H[p - 1]
  M far;                     // p != index + 1
  WtaState(const LeftWtaRows& rows, const std::uint16_t* h_prev, int x, V p0_minus_1)
      : b(Lanes::load(rows.best + x)),
        i(Lanes::load(rows.index + x)),
        s(Lanes::load(rows.other + x)),
        q(Lanes::load(rows.best_before + x)),
        e0(Lanes::load(rows.below + x)),
        e2(Lanes::load(rows.above + x)),
        hp(Lanes::load(h_prev + x)),
        far(Lanes::not_equal(i, p0_minus_1)) {}
  // The aggregated cost hv of disparity index p.
  void step(V hv, V p) {
    const M kept = Lanes::not_less(hv, b);  // not a new best
    s = Lanes::min_where(far, s, hv);
    s = Lanes::select(kept, s, q);
    e2 = Lanes::select(far, e2, hv);
    e0 = Lanes::select(kept, e0, hp);
    q = b;
    b = Lanes::min(b, hv);
    i = Lanes::select(kept, i, p);
    hp = hv;
    far = kept;
  }
  void store(const LeftWtaRows& rows, int x) const {
    Lanes::store(rows.best + x, b);
    Lanes::store(rows.index + x, i);
    Lanes::store(rows.other + x, s);
    Lanes::store(rows.best_before + x, q);
    Lanes::store(rows.below + x, e0);
    Lanes::store(rows.above + x, e2);
  }
  // The state of a row's start: no cost seen yet.
  static void reset(const LeftWtaRows& rows, int x) {
    const V none = Lanes::set1(kNone);
    Lanes::store(rows.best + x, none);
    Lanes::store(rows.best_before + x, none);
    Lanes::store(rows.other + x, none);
    Lanes::store(rows.index + x, Lanes::set1(0));
  }
};
