//! The bench report as a markdown table.

use super::BenchReport;

impl BenchReport {
    /// The table for people (markdown).
    pub fn to_markdown(&self) -> String {
        let mut out = format!(
            "{} ({}x{}) on {} ({}); {} frames after {} warm-up, {}\n\n",
            self.scene,
            self.width,
            self.height,
            self.device,
            self.driver,
            self.frames,
            self.warmup,
            if self.readback {
                "with readback".to_string()
            } else if self.frames_in_flight > 1 {
                format!(
                    "no readback; each frame alone, and pipelined with {} frames in flight \
                     (the interval between completed frames)",
                    self.frames_in_flight
                )
            } else {
                "no readback".to_string()
            }
        );
        let pipelined = self.variants.iter().any(|v| v.pipelined.is_some());
        let (extra_head, extra_rule) = if pipelined {
            (" pipelined ms | pipelined FPS |", "---:|---:|")
        } else {
            ("", "")
        };
        out.push_str(&format!(
            "| variant | median ms | min ms | max ms | FPS |{extra_head} max LSB | p99 LSB | mean LSB | max rel. err. | PSNR dB | NaN/Inf |\n"
        ));
        out.push_str(&format!(
            "|---|---:|---:|---:|---:|{extra_rule}---:|---:|---:|---:|---:|---:|\n"
        ));
        for v in &self.variants {
            let errors = match &v.error {
                Some(e) => format!(
                    "{} | {} | {:.4} | {:.2e} | {} | {}",
                    e.max_lsb,
                    e.p99_lsb,
                    e.mean_lsb,
                    e.max_relative,
                    e.psnr_db.map_or("∞".to_string(), |p| format!("{p:.1}")),
                    e.non_finite
                ),
                None => "– | – | – | – | – | –".to_string(),
            };
            let piped = match (&v.pipelined, pipelined) {
                (Some(p), _) => format!(" {:.3} | {:.1} |", p.median_ms, p.fps),
                (None, true) => " – | – |".to_string(),
                (None, false) => String::new(),
            };
            out.push_str(&format!(
                "| {} | {:.3} | {:.3} | {:.3} | {:.1} |{piped} {errors} |\n",
                v.name, v.median_ms, v.min_ms, v.max_ms, v.fps,
            ));
        }
        out
    }
}
