// Census matcher, the scratch memory of one band (included by kernels.inc): the rows both band
// implementations keep, laid out in the band's CensusWorkspace (kept between frames).

inline std::size_t round_up(std::size_t v, std::size_t m) {
  return (v + m - 1) / m * m;
}

// The sizes of a band's scratch rows, in elements; each implementation has its own
// (pixels_layout, pairs_layout).
struct BandLayout {
  std::size_t width_padded = 0;     // a row's length: the image width rounded up to a byte vector
  std::size_t ring_rows = 0;        // raw-cost rows of the ring: window rows x disparities
  std::size_t sum_rows = 0;         // column-sum rows
  std::size_t sum_pad = 0;          //   entries before a row (edge replicas)
  std::size_t sum_stride = 0;       //   distance between two of them
  std::size_t feature_pad = 0;      // feature rows: entries before and after a row
  std::size_t feature_stride = 0;   //   distance between two of them
  std::size_t h_rows = 0;           // rows of a group's aggregated costs H
  std::size_t h_pad = 0;            //   entries before a row (kNone)
  std::size_t h_stride = 0;         //   distance between two of them
  std::size_t right_pad = 0;        // right WTA rows (best, index): entries before a row
  std::size_t right_stride = 0;     //   distance between the two
  std::size_t natural_rows = 0;     // rows of results in pixel order (after the pairs)
  std::size_t right_disparity = 0;  // entries of the right disparity row
};

// A band's scratch rows, named; pointers to a row's first entry (its padding before it).
struct BandScratch {
  std::uint8_t* ring;   // raw costs of the window's rows, one row per (row, disparity)
  std::uint16_t* sums;  // the column-sum rows, sums_size entries from here
  std::size_t sums_size;
  FeatureRows left, right;        // the feature rows of the image row entering the window
  LeftWtaRows wta;                // the left winner-take-all's state
  std::uint16_t* h;               // H row 0 of the group; row j at h + j * h_stride
  std::uint16_t* right_best;      // the right winner-take-all's best cost per right pixel
  std::uint16_t* right_index;     //   and its disparity index
  std::uint16_t* natural;         // natural_rows rows of results in pixel order (or null)
  std::int16_t* right_disparity;  // the row's right->left disparities, -1 = none
};

// Sizes the workspace's buffers for layout l (each 64-byte aligned: AlignedBuffer; a row is
// aligned as far as the sizes before it make it: the kernels load unaligned) and names the rows
// in them. The H rows start as kNone, padding included: a band keeps it so.
inline BandScratch lay_out(const BandLayout& l, CensusWorkspace& ws) {
  const std::size_t wpad = l.width_padded;
  BandScratch s{};
  s.ring = ws.ring.reserve(l.ring_rows * wpad + 64);
  s.sums_size = l.sum_rows * l.sum_stride;
  s.sums = ws.vertical.reserve(s.sums_size + 64);
  std::uint8_t* features = ws.right_rows.reserve(l.feature_stride * 12 + 64);
  for (std::size_t k = 0; k < 6; ++k) {
    s.left.plane[k] = features + k * l.feature_stride + l.feature_pad;
    s.right.plane[k] = features + (6 + k) * l.feature_stride + l.feature_pad;
  }
  // One buffer of 16-bit rows: the left WTA state (6 rows), the H rows, the right WTA state
  // (2 rows), the natural rows.
  const std::size_t h_size = l.h_stride * l.h_rows;
  std::uint16_t* rows =
      ws.lane_scratch.reserve(6 * wpad + h_size + 2 * l.right_stride + l.natural_rows * wpad + 64);
  s.wta = {rows, rows + wpad, rows + 2 * wpad, rows + 3 * wpad, rows + 4 * wpad, rows + 5 * wpad};
  std::uint16_t* h_rows = rows + 6 * wpad;
  std::fill(h_rows, h_rows + h_size, kNone);
  s.h = h_rows + l.h_pad;
  s.right_best = h_rows + h_size + l.right_pad;
  s.right_index = s.right_best + l.right_stride;
  s.natural = l.natural_rows > 0 ? h_rows + h_size + 2 * l.right_stride : nullptr;
  s.right_disparity = ws.right_disparity.reserve(l.right_disparity + 64);
  return s;
}
