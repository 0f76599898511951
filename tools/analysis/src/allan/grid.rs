//! Log-spaced cluster lengths m = round(10^(j/p)), j = 0, 1, 2, …, without repeats.

/// An endless increasing sequence of cluster lengths, `per_decade` to a decade.
#[derive(Debug, Clone)]
pub struct LogGrid {
    per_decade: f64,
    j: u32,
    last: u64,
}

impl LogGrid {
    pub fn new(per_decade: u32) -> Self {
        Self {
            per_decade: f64::from(per_decade.max(1)),
            j: 0,
            last: 0,
        }
    }
}

impl Iterator for LogGrid {
    type Item = u64;

    fn next(&mut self) -> Option<u64> {
        loop {
            let m = 10f64.powf(f64::from(self.j) / self.per_decade).round() as u64;
            self.j += 1;
            if m > self.last {
                self.last = m;
                return Some(m);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ten_per_decade() {
        let m: Vec<u64> = LogGrid::new(10).take_while(|m| *m <= 100).collect();
        assert_eq!(
            m,
            [1, 2, 3, 4, 5, 6, 8, 10, 13, 16, 20, 25, 32, 40, 50, 63, 79, 100]
        );
    }
}
