//! Standard normal draws for every lane, each lane from its own stream: the bits that
//! `rand_distr::StandardNormal` gives on that stream (issue 18: the seeds of a lane group draw
//! their noise here; a seed's row must stay `simulate`'s bit for bit).
//!
//! `StandardNormal` is a ziggurat of 256 layers (Marsaglia and Tsang; Doornik's variant): one
//! 64-bit word `w` from the stream gives the layer `i = w mod 256` and `u` in `[-1, 1)` from
//! its top 52 bits, and `x = u x_i` is the draw when `|x| < x_{i+1}` (about 99 % of draws);
//! otherwise it goes on with more words (the wedge test, the tail). Here every lane takes its
//! word from its own stream, the common case runs on the lanes at once (a gather of
//! `(x_i, x_{i+1})`, a multiply, a compare), and a lane that leaves it is drawn again by
//! `StandardNormal` itself on its stream with that word replayed first, so it takes whatever
//! branch the sampler takes. Only the first test is written here; the sampler's own code
//! decides every other case.
//!
//! The layer edges `x_i` are read off `StandardNormal` once per process (its tables are
//! private to `rand_distr`): a scripted word with `u = 2^-20` exactly (`v - 3` for
//! `v = 3 + 2^-20` in `[2, 4)`, Sterbenz) and layer `i` returns `2^-20 x_i`, exact, in the
//! first test for `i < 255`; layer 255 (whose `x_256 = 0` never passes that test) is read
//! from the wedge test, accepted by a second word of all ones. The reading checks the probes
//! (the words each took, edges positive, finite and decreasing); if a check fails, every lane
//! draws by `StandardNormal` lane by lane, as before. That does not prove a later
//! `rand_distr` samples as 0.5.1 does: the tests do, comparing every path with
//! `StandardNormal` over long streams and every batch row with the scalar loop
//! (rust/lanes/normal.rs, rust/monte_carlo.rs).

use std::sync::OnceLock;

use rand::RngCore;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

use super::{gather, Lane, LaneMask};

/// The exponent field of `[2, 4)`: `bits >> 12` under it is `v` of the word.
const EXPONENT_2: u64 = 0x4000_0000_0000_0000;
/// The mantissa of `v = 3 + 2^-20` (so `u = 2^-20`), above the 12 layer-and-spare bits.
const PROBE_MANTISSA: u64 = (1 << 51) | (1 << 31);
/// `2^20`, which undoes the probe's `u`.
const PROBE_SCALE: f64 = 1_048_576.0;

/// `(x_i, x_{i+1})` of every layer `i`, in the gather's row form; `x_256` is stored as `-1`,
/// so layer 255 always goes to the sampler.
pub(crate) struct NormalTable {
    rows: [[f64; 2]; 256],
}

/// A stream that replays one word it already gave, then goes on (the draw of a lane that left
/// the common case). `StandardNormal` asks for 64-bit words only (its layer word, its
/// uniforms: rand_distr 0.5.1); once the word is replayed, every call is the stream's own, and
/// a 32-bit or byte request before then (which the sampler does not make) takes the pending
/// word's bits.
struct Replay<'a> {
    first: Option<u64>,
    rng: &'a mut ChaCha8Rng,
}

impl RngCore for Replay<'_> {
    fn next_u32(&mut self) -> u32 {
        match self.first.take() {
            Some(w) => w as u32,
            None => self.rng.next_u32(),
        }
    }
    fn next_u64(&mut self) -> u64 {
        self.first.take().unwrap_or_else(|| self.rng.next_u64())
    }
    fn fill_bytes(&mut self, dst: &mut [u8]) {
        if self.first.is_some() {
            rand::rand_core::impls::fill_bytes_via_next(self, dst)
        } else {
            self.rng.fill_bytes(dst)
        }
    }
}

/// A stream of given words (then a word that every sampler of this kind accepts at once), and
/// how many it gave: the probe.
struct Script {
    words: [u64; 2],
    used: usize,
}

impl RngCore for Script {
    fn next_u32(&mut self) -> u32 {
        self.next_u64() as u32
    }
    fn next_u64(&mut self) -> u64 {
        let w = self.words.get(self.used).copied().unwrap_or(probe_word(1));
        self.used += 1;
        w
    }
    fn fill_bytes(&mut self, dst: &mut [u8]) {
        rand::rand_core::impls::fill_bytes_via_next(self, dst)
    }
}

/// The word of layer `i` whose `u` is `2^-20`.
fn probe_word(i: u64) -> u64 {
    (PROBE_MANTISSA << 12) | i
}

impl NormalTable {
    /// The table read off `StandardNormal` (module comment), once per process; `None` if the
    /// sampler does not read as expected.
    pub(crate) fn get() -> Option<&'static NormalTable> {
        static TABLE: OnceLock<Option<NormalTable>> = OnceLock::new();
        TABLE.get_or_init(Self::read).as_ref()
    }

    fn read() -> Option<NormalTable> {
        let mut edges = [0.0; 256];
        for (i, edge) in edges.iter_mut().enumerate() {
            // Layer 255 fails the first test; a second word of all ones (a uniform just below
            // 1) passes the wedge test, which returns the same `x`.
            let (second, expected) = if i == 255 { (u64::MAX, 2) } else { (0, 1) };
            let mut script = Script {
                words: [probe_word(i as u64), second],
                used: 0,
            };
            let x: f64 = StandardNormal.sample(&mut script);
            if script.used != expected {
                return None;
            }
            *edge = x * PROBE_SCALE;
        }
        let ordered = edges.windows(2).all(|p| p[0] > p[1]);
        if !ordered || !edges.iter().all(|x| x.is_finite() && *x > 0.0) {
            return None;
        }
        let rows = std::array::from_fn(|i| [edges[i], edges.get(i + 1).copied().unwrap_or(-1.0)]);
        Some(NormalTable { rows })
    }
}

/// One standard normal draw for each `live` lane `j` from `streams[j]`: the bits
/// `StandardNormal.sample(&mut streams[j])` gives; `0` in the other lanes, whose streams do not
/// move. Without a table (`None`), lane by lane by `StandardNormal`. `live` holds no lane at or
/// beyond `streams.len()` (the lane loop's live rows are its streams).
#[inline(always)]
pub(crate) fn draw<L: Lane>(
    table: Option<&NormalTable>,
    streams: &mut [ChaCha8Rng],
    live: L::Mask,
) -> L {
    let drawing = live.bitmask();
    let mut words = L::splat(0.0).to_array();
    for (j, (v, rng)) in words
        .as_mut()
        .iter_mut()
        .zip(streams.iter_mut())
        .enumerate()
    {
        if drawing & (1 << j) != 0 {
            *v = match table {
                Some(_) => f64::from_bits(rng.next_u64()),
                None => StandardNormal.sample(rng),
            };
        }
    }
    let Some(table) = table else {
        return L::from_array(words);
    };
    // The sampler's first test, on every lane (`rand_distr`'s ziggurat: `u` from the top 52
    // bits in `[2, 4)` less 3, `x = u x_i`, kept when `|x| < x_{i+1}`).
    let w = L::from_array(words);
    let [edge, next_edge] = gather(w, &table.rows);
    let u = w.bits_shr(12).bits_or(EXPONENT_2) - L::splat(3.0);
    let mut x = u * edge;
    let left = (!x.abs().lt(next_edge) & live).bitmask();
    if left != 0 {
        let mut out = x.to_array();
        for (j, rng) in streams.iter_mut().enumerate() {
            if left & (1 << j) != 0 {
                let first = Some(words.as_ref()[j].to_bits());
                out.as_mut()[j] = StandardNormal.sample(&mut Replay { first, rng });
            }
        }
        x = L::from_array(out);
    }
    L::select(live, x, L::splat(0.0))
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;
    use crate::lanes::{run_on, LaneTask, Path};

    /// `steps` draws on every lane of a path from the streams of seeds `0..LANES`, each step
    /// on the lanes of a random live mask (a stream that sits out a step must not move),
    /// against `StandardNormal` on a copy of each stream, bit for bit. Returns how many of the
    /// sampler's draws took more than one word (left the first test), as the copies' word
    /// positions tell.
    struct Draws {
        table: Option<&'static NormalTable>,
        steps: usize,
        /// Lanes without a stream (a group's last, part-filled lanes), never live.
        empty: usize,
    }

    impl LaneTask for Draws {
        type Output = usize;
        #[inline(always)]
        fn run<L: Lane>(self) -> usize {
            let n = L::LANES.saturating_sub(self.empty).max(1);
            let mut streams: Vec<ChaCha8Rng> =
                (0..n as u64).map(crate::simulate::rng_for_seed).collect();
            let mut copies = streams.clone();
            let mut pick = ChaCha8Rng::seed_from_u64(5);
            let mut longer = 0;
            for step in 0..self.steps {
                let mut on = L::splat(0.0).to_array();
                for v in on.as_mut().iter_mut().take(n) {
                    *v = if pick.random_bool(0.8) { 1.0 } else { 0.0 };
                }
                let live = L::from_array(on).gt(L::splat(0.0));
                let got = draw::<L>(self.table, &mut streams, live).to_array();
                for v in &got.as_ref()[n..] {
                    assert_eq!(v.to_bits(), 0, "a lane without a stream draws nothing");
                }
                for (j, copy) in copies.iter_mut().enumerate() {
                    let want = if live.bitmask() & (1 << j) != 0 {
                        let before = copy.get_word_pos();
                        let x: f64 = StandardNormal.sample(copy);
                        longer += usize::from(copy.get_word_pos() - before > 2);
                        x
                    } else {
                        0.0
                    };
                    let lane = got.as_ref()[j];
                    assert_eq!(lane.to_bits(), want.to_bits(), "lane {j} at step {step}");
                }
            }
            for (s, c) in streams.iter().zip(&copies) {
                assert_eq!(s.get_word_pos(), c.get_word_pos());
            }
            longer
        }
    }

    #[test]
    fn the_table_reads_off_the_sampler() {
        let t = NormalTable::get().expect("rand_distr's StandardNormal reads as a ziggurat");
        // Layer 0's edge lies beyond the tail's start `R = 3.6541...`, layer 1's is `R`; the
        // last layer's is about 0.2152 and its upper edge never passes.
        assert!(t.rows[0][0] > 3.6542 && t.rows[0][0] < 4.0);
        assert!((t.rows[1][0] - 3.654_152_885_361_009).abs() < 1e-14);
        assert!(t.rows.windows(2).all(|p| p[0][1] == p[1][0]));
        assert!((t.rows[255][0] - 0.215_241_895_913_273_8).abs() < 1e-15);
        assert_eq!(t.rows[255][1], -1.0);
    }

    /// The scalar twin and every vector path this CPU has.
    fn paths() -> Vec<Path> {
        let mut paths = vec![Path::Scalar];
        paths.extend(crate::lanes::testing::vector_paths_here("normal draws"));
        paths
    }

    #[test]
    fn every_path_draws_the_samplers_bits() {
        for path in paths() {
            for empty in [0, 1] {
                let table = NormalTable::get();
                let steps = 40_000 / path.lanes();
                let longer = run_on(
                    path,
                    Draws {
                        table,
                        steps,
                        empty,
                    },
                );
                // About 1 % of draws leave the first test: these went through the replay.
                assert!(longer > 100, "{path:?}: {longer} longer draws");
            }
        }
    }

    #[test]
    fn without_a_table_every_lane_draws_by_the_sampler() {
        for path in paths() {
            let draws = Draws {
                table: None,
                steps: 2_000,
                empty: 1,
            };
            assert!(run_on(path, draws) > 0);
        }
    }
}
