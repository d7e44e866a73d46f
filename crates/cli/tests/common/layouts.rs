//! Scenario layouts drawn from a seed, the way a new user would try sdmg on grids of their own:
//! the same seed always gives the same files.

/// splitmix64: a small deterministic stream, enough to draw layouts.
pub struct Draw(u64);

impl Draw {
    pub fn new(seed: u64) -> Draw {
        Draw(seed)
    }

    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `lo..=hi`.
    pub fn int(&mut self, lo: u64, hi: u64) -> u64 {
        lo + self.next() % (hi - lo + 1)
    }
}

/// A single-bus layout of DERs 1..=`ders` under the default policy (DVSSS) and periods: each
/// at a position drawn in a 300 m square (tenths of a metre), of a capacity drawn in
/// 1–4 kW, and one load of 3 kW per DER.
pub fn layout(draw: &mut Draw, name: &str, ders: u64) -> String {
    let mut text = format!("name = \"{name}\"\n\n");
    for id in 1..=ders {
        let (x, y) = (draw.int(0, 3000), draw.int(0, 3000));
        let capacity = draw.int(1000, 4000);
        text.push_str(&format!(
            "[[der]]\nid = {id}\nposition = [{}.{}, {}.{}]\ncapacity = {capacity}\n\n",
            x / 10,
            x % 10,
            y / 10,
            y % 10
        ));
    }
    text.push_str(&format!("[[load]]\npower = {}\n", 3000 * ders));
    text
}

/// The family of 40 layouts of 3–13 DERs (seed 23): what `sdmg select` must answer on, with
/// a warning where the power-talk channel would not fit the default tertiary period.
pub fn family() -> Vec<String> {
    let mut draw = Draw::new(23);
    (0..40)
        .map(|i| {
            let ders = draw.int(3, 13);
            layout(&mut draw, &format!("layout {i}"), ders)
        })
        .collect()
}
