#include "dds/cdr_serdata.hpp"

#include <dds/ddsi/q_radmin.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <new>
#include <type_traits>

namespace icom::internal::dds {
namespace {

std::size_t padded(std::size_t size) noexcept {
  return (size + 3) / 4 * 4;
}

// The serialised sample (SDK_DATA), or the nothing that stands for the key of a keyless topic
// (SDK_KEY, and the untyped serdata of the instance map): no bytes then.
struct CdrSerdata {
  ddsi_serdata c;
  Recycler* recycler;  // counted reference; nullptr unless the bytes are in a block of it
  Block block;         // where the bytes are (inline: right after this struct)
  std::size_t offset;  // the sample's first byte in block
  std::uint32_t size;  // the sample's size, padding included
  bool inline_bytes;   // in this allocation (no block to give back)
};
static_assert(std::is_standard_layout_v<CdrSerdata>, "Cyclone sees the ddsi_serdata at offset 0");
static_assert(std::is_trivially_destructible_v<CdrSerdata>);

struct CdrSertype {
  ddsi_sertype c;
  Recycler* recycler;  // counted reference
};
static_assert(std::is_standard_layout_v<CdrSertype>, "Cyclone sees the ddsi_sertype at offset 0");

CdrSerdata* from_c(ddsi_serdata* d) noexcept {
  return reinterpret_cast<CdrSerdata*>(d);
}
const CdrSerdata* from_c(const ddsi_serdata* d) noexcept {
  return reinterpret_cast<const CdrSerdata*>(d);
}
const std::byte* bytes_of(const CdrSerdata* d) noexcept {
  return d->block.data + d->offset;
}

ddsi_serdata* key_of(const ddsi_sertype* type) noexcept {
  auto* d = new (std::nothrow) CdrSerdata{};
  if (d == nullptr) return nullptr;
  ddsi_serdata_init(&d->c, type, SDK_KEY);
  d->c.hash = type->serdata_basehash;  // keyless: one instance
  return &d->c;
}

// A serdata owning `size` bytes plus the zeroed padding to 4: inline below Recycler::kMinKept,
// else in a block of the sertype's recycler.
CdrSerdata* make_sized(const ddsi_sertype* type, std::size_t size) noexcept {
  if (size > UINT32_MAX - 4) return nullptr;
  const std::size_t total = padded(size);
  CdrSerdata* d = nullptr;
  if (total < Recycler::kMinKept) {
    void* memory = ::operator new(sizeof(CdrSerdata) + total, std::nothrow);
    if (memory == nullptr) return nullptr;
    d = new (memory) CdrSerdata{};
    d->inline_bytes = true;
    d->block = {reinterpret_cast<std::byte*>(d + 1), total};
  } else {
    d = new (std::nothrow) CdrSerdata{};
    if (d == nullptr) return nullptr;
    Recycler* recycler = reinterpret_cast<const CdrSertype*>(type)->recycler;
    d->block = recycler->acquire(total);
    if (d->block.data == nullptr) {
      delete d;
      return nullptr;
    }
    recycler->retain();
    d->recycler = recycler;
  }
  d->size = static_cast<std::uint32_t>(total);
  std::memset(d->block.data + size, 0, total - size);
  ddsi_serdata_init(&d->c, type, SDK_DATA);
  d->c.hash = type->serdata_basehash;
  return d;
}

void serdata_free(ddsi_serdata* dc) {
  auto* d = from_c(dc);
  if (d->inline_bytes) {
    ::operator delete(d);
    return;
  }
  if (d->recycler != nullptr) {
    d->recycler->release(d->block);
    d->recycler->drop();
  }
  delete d;
}

bool serdata_eqkey(const ddsi_serdata*, const ddsi_serdata*) {
  return true;  // keyless
}

uint32_t serdata_get_size(const ddsi_serdata* d) {
  return from_c(d)->size;
}

// Received bytes keep their size as sent (no padding added: the format ignores what follows
// the last member, and a peer's size need not be a multiple of 4).
CdrSerdata* received(CdrSerdata* d, std::size_t size) noexcept {
  d->size = static_cast<std::uint32_t>(size);
  return d;
}

ddsi_serdata* serdata_from_ser(const ddsi_sertype* type, ddsi_serdata_kind kind, const nn_rdata* fragchain,
                               size_t size) {
  if (kind != SDK_DATA) return key_of(type);
  CdrSerdata* d = make_sized(type, size);
  if (d == nullptr) return nullptr;
  // The fragments cover [0, size) in order (they may overlap; Cyclone passes complete samples).
  std::size_t off = 0;
  for (const nn_rdata* f = fragchain; f != nullptr && off < size; f = f->nextfrag) {
    if (f->min > off) break;  // a hole: refused below
    const std::size_t end = std::min<std::size_t>(f->maxp1, size);
    if (end <= off) continue;
    const unsigned char* payload = NN_RMSG_PAYLOADOFF(f->rmsg, NN_RDATA_PAYLOAD_OFF(f));
    std::memcpy(d->block.data + d->offset + off, payload + (off - f->min), end - off);
    off = end;
  }
  if (off != size) {
    serdata_free(&d->c);
    return nullptr;
  }
  return &received(d, size)->c;
}

ddsi_serdata* serdata_from_ser_iov(const ddsi_sertype* type, ddsi_serdata_kind kind, ddsrt_msg_iovlen_t niov,
                                   const ddsrt_iovec_t* iov, size_t size) {
  if (kind != SDK_DATA) return key_of(type);
  CdrSerdata* d = make_sized(type, size);
  if (d == nullptr) return nullptr;
  std::size_t off = 0;
  for (ddsrt_msg_iovlen_t i = 0; i < niov && off < size; ++i) {
    const std::size_t n = std::min<std::size_t>(iov[i].iov_len, size - off);
    std::memcpy(d->block.data + d->offset + off, iov[i].iov_base, n);
    off += n;
  }
  if (off != size) {
    serdata_free(&d->c);
    return nullptr;
  }
  return &received(d, size)->c;
}

ddsi_serdata* serdata_from_keyhash(const ddsi_sertype* type, const ddsi_keyhash*) {
  return key_of(type);
}

// icom never dds_write()s nor dds_take()s samples of these types (only their CDR): a sample
// has no C representation here.
ddsi_serdata* serdata_from_sample(const ddsi_sertype*, ddsi_serdata_kind, const void*) {
  return nullptr;
}

bool serdata_to_sample(const ddsi_serdata* d, void*, void**, void*) {
  return d->kind != SDK_DATA;  // a key of a keyless type: nothing to fill in
}

void serdata_to_ser(const ddsi_serdata* dc, size_t off, size_t sz, void* buf) {
  std::memcpy(buf, bytes_of(from_c(dc)) + off, sz);
}

ddsi_serdata* serdata_to_ser_ref(const ddsi_serdata* dc, size_t off, size_t sz, ddsrt_iovec_t* ref) {
  ref->iov_base = const_cast<std::byte*>(bytes_of(from_c(dc)) + off);
  ref->iov_len = static_cast<decltype(ref->iov_len)>(sz);
  return ddsi_serdata_ref(dc);
}

void serdata_to_ser_unref(ddsi_serdata* d, const ddsrt_iovec_t*) {
  ddsi_serdata_unref(d);
}

ddsi_serdata* serdata_to_untyped(const ddsi_serdata* dc) {
  ddsi_serdata* d = key_of(dc->type);
  if (d != nullptr) d->type = nullptr;  // untyped: may outlive the sertype
  return d;
}

bool serdata_untyped_to_sample(const ddsi_sertype*, const ddsi_serdata*, void*, void**, void*) {
  return true;  // keyless: no key fields
}

size_t serdata_print(const ddsi_sertype* type, const ddsi_serdata* dc, char* buf, size_t size) {
  const int n = std::snprintf(buf, size, "%s, %u bytes of CDR", type != nullptr ? type->type_name : "?",
                              static_cast<unsigned>(from_c(dc)->size));
  return n < 0 ? 0 : static_cast<size_t>(n);
}

void serdata_get_keyhash(const ddsi_serdata*, ddsi_keyhash* buf, bool) {
  std::memset(buf->value, 0, sizeof buf->value);  // keyless
}

#ifdef DDS_HAS_SHM
uint32_t serdata_iox_size(const ddsi_serdata*) {
  return 0;  // icom's topics never use Cyclone's iceoryx path
}
ddsi_serdata* serdata_from_iox(const ddsi_sertype*, ddsi_serdata_kind, void*, void*) {
  return nullptr;
}
#endif

const ddsi_serdata_ops kSerdataOps = {
    serdata_eqkey,        serdata_get_size,    serdata_from_ser,    serdata_from_ser_iov,
    serdata_from_keyhash, serdata_from_sample, serdata_to_ser,      serdata_to_ser_ref,
    serdata_to_ser_unref, serdata_to_sample,   serdata_to_untyped,  serdata_untyped_to_sample,
    serdata_free,         serdata_print,       serdata_get_keyhash,
#ifdef DDS_HAS_SHM
    serdata_iox_size,     serdata_from_iox,
#endif
};

// ---- sertype ----------------------------------------------------------------------------------------------

// Samples as Cyclone's generic code allocates them (dds_read with loans; icom never reads
// samples): one opaque word each.
constexpr std::size_t kSampleSize = sizeof(void*);

void sertype_free(ddsi_sertype* tc) {
  auto* t = reinterpret_cast<CdrSertype*>(tc);
  ddsi_sertype_fini(tc);
  t->recycler->drop();
  delete t;
}

void sertype_zero_samples(const ddsi_sertype*, void* samples, size_t count) {
  std::memset(samples, 0, kSampleSize * count);
}

void sertype_realloc_samples(void** ptrs, const ddsi_sertype*, void* old, size_t oldcount, size_t count) {
  auto* samples = static_cast<char*>(oldcount == count ? old : dds_realloc(old, kSampleSize * count));
  if (samples != nullptr && count > oldcount)
    std::memset(samples + kSampleSize * oldcount, 0, kSampleSize * (count - oldcount));
  for (size_t i = 0; i < count; ++i) ptrs[i] = samples != nullptr ? samples + kSampleSize * i : nullptr;
}

void sertype_free_samples(const ddsi_sertype*, void** ptrs, size_t count, dds_free_op_t op) {
  if (count == 0 || ptrs[0] == nullptr) return;
  if ((op & DDS_FREE_ALL_BIT) != 0) dds_free(ptrs[0]);
}

bool sertype_equal(const ddsi_sertype*, const ddsi_sertype*) {
  return true;  // Cyclone compared the names and operations: bytes of the same DDS type
}

uint32_t sertype_hash(const ddsi_sertype*) {
  return 0x1c0ec11u;
}

size_t sertype_serialized_size(const ddsi_sertype*, const void*) {
  return 0;  // no samples (serdata_from_sample)
}

bool sertype_serialize_into(const ddsi_sertype*, const void*, void*, size_t) {
  return false;
}

const ddsi_sertype_ops kSertypeOps = {
    ddsi_sertype_v0,
    nullptr,  // arg
    sertype_free,
    sertype_zero_samples,
    sertype_realloc_samples,
    sertype_free_samples,
    sertype_equal,
    sertype_hash,
    nullptr,  // type_id: no XTypes type information (as rmw_cyclonedds)
    nullptr,  // type_map
    nullptr,  // type_info
    nullptr,  // derive_sertype: one serialised form (XCDR1)
    sertype_serialized_size,
    sertype_serialize_into,
};

}  // namespace

ddsi_sertype* make_cdr_sertype(const char* type_name, Recycler* recycler) {
  auto* t = new CdrSertype{};
  ddsi_sertype_init_flags(&t->c, type_name, &kSertypeOps, &kSerdataOps, DDSI_SERTYPE_FLAG_TOPICKIND_NO_KEY);
  t->c.allowed_data_representation = DDS_DATA_REPRESENTATION_FLAG_XCDR1;
  recycler->retain();
  t->recycler = recycler;
  return &t->c;
}

bool is_cdr_sertype(const ddsi_sertype* type) noexcept {
  return type != nullptr && type->serdata_ops == &kSerdataOps;
}

ddsi_serdata* make_cdr_serdata(const ddsi_sertype* type, std::size_t size, std::byte*& out) noexcept {
  CdrSerdata* d = make_sized(type, size);
  if (d == nullptr) return nullptr;
  out = d->block.data + d->offset;
  return &d->c;
}

ddsi_serdata* wrap_cdr_block(const ddsi_sertype* type, Recycler* recycler, Block block, std::size_t offset,
                             std::uint32_t size) noexcept {
  auto* d = new (std::nothrow) CdrSerdata{};
  if (d == nullptr) {
    recycler->release(block);
    return nullptr;
  }
  recycler->retain();
  d->recycler = recycler;
  d->block = block;
  d->offset = offset;
  d->size = size;
  ddsi_serdata_init(&d->c, type, SDK_DATA);
  d->c.hash = type->serdata_basehash;
  return &d->c;
}

}  // namespace icom::internal::dds
