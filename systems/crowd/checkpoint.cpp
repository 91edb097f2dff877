// Crowd checkpoints (see checkpoint.hpp).
#include "systems/crowd/checkpoint.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <system_error>

#include "ecs/hash.hpp"

namespace simhuman::crowd {

namespace {

constexpr char kMagic[8] = {'S', 'H', 'C', 'R', 'W', 'D', 'C', 'K'};
constexpr std::size_t kMaxPeople = std::size_t{1} << 26, kMaxRecord = std::size_t{1} << 24;

void put_string(ByteWriter& o, const std::string& s) {
  o.put(static_cast<std::uint32_t>(s.size()));
  o.put_bytes(std::as_bytes(std::span(s.data(), s.size())));
}
std::string get_string(ByteReader& in, const char* what) {
  const auto n = in.get<std::uint32_t>(what);
  if (n > 4096) in.fail(std::string(what) + ": " + std::to_string(n) + " bytes, expected at most 4096");
  const auto b = in.take(n, what);
  return std::string(reinterpret_cast<const char*>(b.data()), b.size());
}

std::uint64_t hash_bytes(std::span<const std::byte> b) {
  ecs::Hasher h;
  h.bytes(b.data(), b.size());
  return h.value();
}

}  // namespace

void write_stats(const CrowdStats& s, ByteWriter& o) {
  for (const std::uint32_t v : {s.people, s.left, s.arrived}) o.put(v);
  o.put(static_cast<std::uint32_t>(s.exits.size()));
  for (const ExitCount& e : s.exits) {
    o.put(e.count);
    o.put(e.first);
    o.put(e.last);
  }
  o.put_vector(s.line_crossings);
  o.put(static_cast<std::uint32_t>(s.areas.size()));
  for (const auto& a : s.areas) {
    o.put(static_cast<std::uint32_t>(a.size()));
    for (const AreaSample& x : a) {
      o.put(x.time);
      o.put(x.people);
      o.put(x.density);
      o.put(x.speed);
    }
  }
  o.put_vector(s.travel_times);
  o.put(static_cast<std::uint32_t>(s.inside.size()));
  for (const auto& [t, n] : s.inside) {
    o.put(t);
    o.put(n);
  }
  o.put(s.overlaps_deeper_than_1cm);
  o.put(s.max_overlap);
  o.put(s.inside_walls);
  o.put(s.max_wall_depth);
  o.put(s.max_foot_skate);
  o.put(s.skate_steps);
  o.put(s.density.origin);
  o.put(s.density.cell);
  o.put(static_cast<std::int32_t>(s.density.width));
  o.put(static_cast<std::int32_t>(s.density.height));
  o.put_vector(s.density.person_seconds);
  o.put(s.density.seconds);
  o.put(s.last_sample);
  o.put(s.ticks);
}

CrowdStats read_stats(ByteReader& in) {
  constexpr std::size_t big = std::size_t{1} << 28;
  CrowdStats s;
  s.people = in.get<std::uint32_t>("people");
  s.left = in.get<std::uint32_t>("left");
  s.arrived = in.get<std::uint32_t>("arrived");
  const auto exits = in.get<std::uint32_t>("exit count");
  if (exits > (1u << 16)) in.fail(std::to_string(exits) + " exits, expected at most 65536");
  s.exits.resize(exits);
  for (ExitCount& e : s.exits) {
    e.count = in.get<std::uint32_t>("an exit's count");
    e.first = in.get<double>("an exit's first");
    e.last = in.get<double>("an exit's last");
  }
  s.line_crossings = in.get_vector<std::uint32_t>("line crossings", 1u << 16);
  const auto areas = in.get<std::uint32_t>("area count");
  if (areas > (1u << 16)) in.fail(std::to_string(areas) + " areas, expected at most 65536");
  s.areas.resize(areas);
  for (auto& a : s.areas) {
    const auto k = in.get<std::uint32_t>("sample count");
    if (k > in.left() / 20) in.fail(std::to_string(k) + " samples, more than the bytes left hold");
    a.resize(k);
    for (AreaSample& x : a) {
      x.time = in.get<double>("a sample's time");
      x.people = in.get<std::uint32_t>("a sample's people");
      x.density = in.get<float>("a sample's density");
      x.speed = in.get<float>("a sample's speed");
    }
  }
  s.travel_times = in.get_vector<double>("travel times", big);
  const auto inside = in.get<std::uint32_t>("inside count");
  if (inside > in.left() / 12) in.fail(std::to_string(inside) + " samples inside, more than the bytes left hold");
  s.inside.resize(inside);
  for (auto& [t, n] : s.inside) {
    t = in.get<double>("a time");
    n = in.get<std::uint32_t>("people inside");
  }
  s.overlaps_deeper_than_1cm = in.get<std::uint64_t>("overlaps");
  s.max_overlap = in.get<float>("max overlap");
  s.inside_walls = in.get<std::uint64_t>("inside walls");
  s.max_wall_depth = in.get<float>("max wall depth");
  s.max_foot_skate = in.get<float>("max foot skate");
  s.skate_steps = in.get<std::uint64_t>("skate steps");
  s.density.origin = in.get<glm::vec2>("density origin");
  s.density.cell = in.get<float>("density cell");
  s.density.width = in.get<std::int32_t>("density width");
  s.density.height = in.get<std::int32_t>("density height");
  s.density.person_seconds = in.get_vector<float>("density map", big);
  if (s.density.width < 0 || s.density.height < 0 ||
      s.density.person_seconds.size() !=
          static_cast<std::size_t>(s.density.width) * static_cast<std::size_t>(s.density.height))
    in.fail("a density map of " + std::to_string(s.density.person_seconds.size()) + " cells, expected " +
            std::to_string(s.density.width) + " x " + std::to_string(s.density.height));
  s.density.seconds = in.get<double>("density seconds");
  s.last_sample = in.get<double>("last sample");
  s.ticks = in.get<std::uint64_t>("ticks");
  if (!in.done()) in.fail(std::to_string(in.left()) + " bytes after the statistics");
  return s;
}

Bytes checkpoint_bytes(const Checkpoint& c) {
  if (c.ids.size() != c.records.size() || c.ids.size() != c.positions.size())
    throw CheckpointError("checkpoint: " + std::to_string(c.ids.size()) + " ids, " +
                          std::to_string(c.positions.size()) + " positions and " + std::to_string(c.records.size()) +
                          " records: they must match");
  ByteWriter o;
  o.put_bytes(std::as_bytes(std::span(kMagic)));
  o.put(kCheckpointVersion);
  o.put(kPersonStateVersion);
  put_string(o, c.scene);
  o.put(c.fingerprint);
  o.put(c.seed);
  o.put(static_cast<std::uint8_t>(c.walkers));
  o.put(c.fixed_dt);
  o.put(c.fixed_tick);
  o.put(c.frame);
  o.put(c.elapsed);
  ByteWriter st;
  write_stats(c.stats, st);
  o.put(static_cast<std::uint64_t>(st.bytes().size()));
  o.put_bytes(st.bytes());
  o.put(static_cast<std::uint32_t>(c.records.size()));
  for (std::size_t k = 0; k < c.records.size(); ++k) {
    o.put(c.ids[k]);
    o.put(c.positions[k]);
    o.put(static_cast<std::uint32_t>(c.records[k].size()));
    o.put_bytes(c.records[k]);
  }
  o.put(hash_bytes(o.bytes()));
  return o.bytes();
}

Checkpoint parse_checkpoint(std::span<const std::byte> bytes, const std::string& where) {
  try {
    ByteReader in(bytes, where);
    const auto magic = in.take(sizeof kMagic, "the magic SHCRWDCK");
    if (std::memcmp(magic.data(), kMagic, sizeof kMagic) != 0)
      throw CheckpointError(where + ": not a simhuman crowd checkpoint (it does not start with SHCRWDCK)");
    const auto version = in.get<std::uint32_t>("the version");
    const auto person_version = in.get<std::uint32_t>("the person record version");
    if (version != kCheckpointVersion || person_version != kPersonStateVersion)
      throw CheckpointError(where + ": checkpoint version " + std::to_string(version) + " with person records of " +
                            std::to_string(person_version) + "; this simhuman reads " +
                            std::to_string(kCheckpointVersion) + " and " + std::to_string(kPersonStateVersion));
    // The hash over everything before it: a file cut short or changed is refused
    // here, before anything in it is believed.
    if (bytes.size() < in.offset() + sizeof(std::uint64_t)) in.fail("truncated: no room for the run and its hash");
    std::uint64_t stored;
    std::memcpy(&stored, bytes.data() + bytes.size() - sizeof stored, sizeof stored);
    if (stored != hash_bytes(bytes.first(bytes.size() - sizeof stored)))
      throw CheckpointError(where + ": the checkpoint is damaged or truncated (its hash does not match its " +
                            std::to_string(bytes.size()) + " bytes)");
    ByteReader body(bytes.first(bytes.size() - sizeof stored), where);
    (void)body.take(in.offset(), "the header");
    Checkpoint c;
    c.scene = get_string(body, "the scene name");
    c.fingerprint = body.get<std::uint64_t>("the scene fingerprint");
    c.seed = body.get<std::uint64_t>("the seed");
    const auto walkers = body.get<std::uint8_t>("the locomotion");
    if (walkers > 1) body.fail("the locomotion " + std::to_string(walkers) + ", expected 0 (points) or 1 (walkers)");
    c.walkers = walkers != 0;
    c.fixed_dt = body.get_finite<double>("the fixed dt");
    if (!(c.fixed_dt > 0 && c.fixed_dt <= 1))
      body.fail("a fixed dt of " + std::to_string(c.fixed_dt) + " s, expected (0, 1]");
    c.fixed_tick = body.get<std::uint64_t>("the ticks done");
    c.frame = body.get<std::uint64_t>("the frames");
    c.elapsed = body.get<double>("the elapsed time");
    const auto stats_size = body.get<std::uint64_t>("the statistics' size");
    if (stats_size > body.left())
      body.fail("statistics of " + std::to_string(stats_size) + " bytes, more than is left");
    ByteReader st(body.take(static_cast<std::size_t>(stats_size), "the statistics"), where + ", its statistics");
    c.stats = read_stats(st);
    const auto people = body.get<std::uint32_t>("the people count");
    if (people > kMaxPeople || people > body.left() / 16)
      body.fail(std::to_string(people) + " people, more than the bytes left hold");
    c.ids.reserve(people);
    c.positions.reserve(people);
    c.records.reserve(people);
    for (std::uint32_t k = 0; k < people; ++k) {
      c.ids.push_back(body.get<std::uint32_t>("a person's id"));
      c.positions.push_back(body.get_finite<glm::vec2>("a person's position"));
      const auto size = body.get<std::uint32_t>("a record's length");
      if (size > kMaxRecord) body.fail("a record of " + std::to_string(size) + " bytes");
      const auto r = body.take(size, "a person's record");
      c.records.emplace_back(r.begin(), r.end());
    }
    if (!body.done()) body.fail(std::to_string(body.left()) + " bytes after the last person");
    return c;
  } catch (const PersonStateError& e) {
    throw CheckpointError(e.what());
  }
}

void write_checkpoint(const std::filesystem::path& file, const Checkpoint& c) {
  const Bytes b = checkpoint_bytes(c);
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw CheckpointError(tmp.string() + ": cannot write: " + std::strerror(errno));
    out.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
    out.flush();
    if (!out) throw CheckpointError(tmp.string() + ": writing failed: " + std::strerror(errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw CheckpointError(file.string() + ": cannot replace it with " + tmp.string() + ": " + ec.message());
}

Checkpoint read_checkpoint(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw CheckpointError(file.string() + ": cannot open: " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0 || size > (std::streamoff{1} << 34)) throw CheckpointError(file.string() + ": cannot tell its size");
  in.seekg(0);
  Bytes b(static_cast<std::size_t>(size));
  in.read(reinterpret_cast<char*>(b.data()), size);
  if (!in) throw CheckpointError(file.string() + ": reading failed");
  return parse_checkpoint(b, file.string());
}

}  // namespace simhuman::crowd
