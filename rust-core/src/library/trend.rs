//! A physical sample's parameters over its scan dates: the records of one sample
//! ([`super::Entry::sample`]) by date, as a table — the CSV of [`super::table`], one row per
//! scan, every ISO 25178 parameter of its stored analysis (the default analysis of the whole
//! scan) and the spectrum's dominant period, lay and PSD slope — and a plot of each of those
//! against the days since the first scan ([`crate::plots::trend`]). Written as [`TREND_CSV`]
//! and [`crate::plots::TREND_FILE`], staged all or nothing.

use std::path::Path;

use super::record::day_number;
use super::table::{self, SPECTRUM_COLUMNS};
use super::{Library, Record};
use crate::error::Result;
use crate::plots::{self, Plot, Series};
use crate::staging::{self, Staging};

/// The table of the trend.
pub const TREND_CSV: &str = "trend.csv";

/// One sample's records by date.
#[derive(Debug, Clone, PartialEq)]
pub struct Trend {
    /// The sample.
    pub sample: String,
    /// Its records, by date then name.
    pub records: Vec<Record>,
}

impl Library {
    /// The trend of `sample` (module doc); a sample without records is an error listing the
    /// library's samples.
    pub fn trend(&self, sample: &str) -> Result<Trend> {
        let records = self.records_of_sample(sample)?;
        if records.is_empty() {
            let known = self.samples()?;
            let known = if known.is_empty() {
                "none has a sample (library add … --sample ID --date YYYY-MM-DD)".to_string()
            } else {
                format!("its samples: {}", known.join(", "))
            };
            return Err(self.error(format!("no record of sample `{sample}`; {known}")));
        }
        Ok(Trend {
            sample: sample.to_string(),
            records,
        })
    }
}

impl Trend {
    /// The first date and every parameter's series, in days since it.
    pub fn series(&self) -> Result<(String, Vec<Series>)> {
        let dated: Vec<(&Record, &str)> = self
            .records
            .iter()
            .filter_map(|r| r.sample.as_ref().map(|(_, d)| (r, d.as_str())))
            .collect();
        let first = dated.first().map_or("", |(_, d)| *d).to_string();
        let origin = day_number(&first)?;
        let days = dated
            .iter()
            .map(|(_, d)| Ok((day_number(d)? - origin) as f64))
            .collect::<Result<Vec<f64>>>()?;
        let names: Vec<String> = dated
            .first()
            .and_then(|(r, _)| r.scan.analysis["parameters"].as_object())
            .map(|p| p.keys().cloned().collect())
            .unwrap_or_default();
        let value = |record: &Record, name: &str| {
            let analysis = &record.scan.analysis;
            analysis["parameters"][name]
                .as_f64()
                .or_else(|| analysis["spectrum"]["summary"][name].as_f64())
        };
        let series = names
            .iter()
            .map(String::as_str)
            .chain(SPECTRUM_COLUMNS)
            .map(|name| {
                let points = dated
                    .iter()
                    .zip(&days)
                    .map(|((record, _), &day)| (day, value(record, name)))
                    .collect();
                (name.to_string(), points)
            })
            .collect();
        Ok((first, series))
    }

    /// The plot of [`Trend::series`].
    pub fn plot(&self) -> Result<Plot> {
        let (first, series) = self.series()?;
        plots::trend(
            &format!(
                "sample {}: {} scans from {first}",
                self.sample,
                self.records.len()
            ),
            &format!("days since {first}"),
            &series,
        )
    }

    /// Writes [`TREND_CSV`] and the plot into `folder` (created if missing), all or nothing;
    /// existing ones are replaced only with `replace`.
    pub fn write(&self, folder: &Path, replace: bool) -> Result<()> {
        self.write_into(Trend::claim(folder, replace, std::iter::empty::<&Path>())?)
    }

    /// Claims `folder` for the trend's files before the trend is read ([`Staging::new`]),
    /// refusing outputs that would replace one of `inputs` (the library file).
    pub fn claim(
        folder: &Path,
        replace: bool,
        inputs: impl IntoIterator<Item = impl AsRef<Path>>,
    ) -> Result<Staging> {
        let names = [TREND_CSV, plots::TREND_FILE];
        let staging = Staging::new(folder, &names, replace)?;
        staging.refuse_inputs(&names, inputs)?;
        Ok(staging)
    }

    /// Writes the trend's files into the folder `staging` claimed ([`Trend::claim`]).
    pub fn write_into(&self, staging: Staging) -> Result<()> {
        staging::write_bytes(
            &staging.path(TREND_CSV),
            table::csv(&self.records).as_bytes(),
        )?;
        self.plot()?.write_png(&staging.path(plots::TREND_FILE))?;
        staging.commit()
    }
}
