// The texture analysis through the wrapper against the CLI's: `microtexture reconstruct` writes
// the default analysis into report.json (key "analysis"), computed by the library's own JSON path;
// the wrapper reaches the same numbers through mt_analyze.
using System;
using System.Globalization;
using System.IO;
using System.Text.RegularExpressions;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class AnalysisTests
    {
        /// <summary>The number (or null: NaN) after "name": in the report's analysis.</summary>
        private static double ReportValue(string report, string name)
        {
            int analysis = report.IndexOf("\"analysis\":", StringComparison.Ordinal);
            Assert.GreaterOrEqual(analysis, 0, "report.json has no analysis");
            Match match = new Regex("\"" + Regex.Escape(name) + "\": (null|[-+0-9.eE]+)")
                .Match(report, analysis);
            Assert.IsTrue(match.Success, name + " is not in report.json's analysis");
            string text = match.Groups[1].Value;
            return text == "null" ? double.NaN : double.Parse(text, CultureInfo.InvariantCulture);
        }

        [Test]
        public void DefaultAnalysisEqualsTheOneInTheClisReport()
        {
            string report = File.ReadAllText(Path.Combine(TestData.CliOutput, "report.json"));
            using (var capture = Capture.Open(TestData.Sample))
            using (var reconstruction = capture.Reconstruct())
            {
                AnalysisParameters parameters = reconstruction.Texture.Analyze();
                Assert.AreEqual(AnalysisParameters.Names.Count, parameters.Values.Count);
                foreach (string name in AnalysisParameters.Names)
                {
                    double expected = ReportValue(report, name), actual = parameters[name];
                    if (double.IsNaN(expected))
                    {
                        Assert.IsNaN(actual, name);
                    }
                    else
                    {
                        // JSON's shortest round-trip text, parsed by Mono: equal to the last bits.
                        Assert.AreEqual(expected, actual, 1e-12 * Math.Abs(expected), name);
                    }
                }
                Assert.AreEqual(0.0, parameters.SFilterMm);
                Assert.AreEqual(0.0, parameters.LFilterMm);
                // The twill's yarn pitch is 0.5 mm, its pixels 0.015 mm.
                Assert.AreEqual(0.5, parameters["dominant_period_mm"], 0.015);
            }
        }

        [Test]
        public void FiltersTakeEffectAndBadOnesAreRefusedNamingTheField()
        {
            using (var capture = Capture.Open(TestData.Sample))
            using (var reconstruction = capture.Reconstruct())
            {
                AnalysisParameters raw = reconstruction.Texture.Analyze(new AnalysisOptions { Form = SurfaceForm.None });
                AnalysisParameters banded = reconstruction.Texture.Analyze(new AnalysisOptions { SFilterMm = 0.05, LFilterMm = 1.0 });
                Assert.AreEqual(1.0, banded.LFilterMm);
                // The L-filter removes the long waves: less height left.
                Assert.Less(banded["Sq_um"], raw["Sq_um"]);
                var error = Assert.Throws<MicroTextureException>(() =>
                    reconstruction.Texture.Analyze(new AnalysisOptions { SFilterMm = 0.5, LFilterMm = 0.2 }));
                Assert.AreEqual(Status.Parameter, error.Status);
                StringAssert.Contains("l_filter_mm", error.Message);
                error = Assert.Throws<MicroTextureException>(() =>
                    reconstruction.Texture.Analyze(new AnalysisOptions { Form = (SurfaceForm)9 }));
                Assert.AreEqual(Status.InvalidArgument, error.Status);
                StringAssert.Contains("MT_FORM_POLYNOMIAL (2)", error.Message);
                Assert.Throws<ArgumentOutOfRangeException>(() =>
                    reconstruction.Texture.Analyze(new AnalysisOptions { Form = SurfaceForm.Polynomial, FormDegree = -1 }));
                Assert.Throws<ArgumentException>(() => { double unused = raw["Sa"]; });
            }
        }

        [Test]
        public void AReconstructionLevelledByFormAndLFilterHoldsTheHeightTheAnalysisFiltersTheSameWay()
        {
            using (var capture = Capture.Open(TestData.Sample))
            using (var plain = capture.Reconstruct())
            using (var levelled = capture.Reconstruct(new ReconstructOptions { Form = SurfaceForm.Plane, LFilterMm = 1.0 }))
            {
                // The same F-operator and L-filter: once on the stored height, once in the analysis.
                AnalysisParameters stored = levelled.Texture.Analyze(new AnalysisOptions { Form = SurfaceForm.None });
                AnalysisParameters analysed = plain.Texture.Analyze(new AnalysisOptions { LFilterMm = 1.0 });
                AnalysisParameters unfiltered = plain.Texture.Analyze();
                Assert.AreEqual(analysed["Sq_um"], stored["Sq_um"], 1e-4 * analysed["Sq_um"]);
                Assert.AreEqual(analysed["Sa_um"], stored["Sa_um"], 1e-4 * analysed["Sa_um"]);
                Assert.Less(stored["Sq_um"], 0.99 * unfiltered["Sq_um"]);
                var error = Assert.Throws<MicroTextureException>(() =>
                    capture.Reconstruct(new ReconstructOptions { LFilterMm = 0.01 }));
                Assert.AreEqual(Status.Parameter, error.Status);
                StringAssert.Contains("l_filter_mm", error.Message);
                error = Assert.Throws<MicroTextureException>(() =>
                    capture.Reconstruct(new ReconstructOptions { RemovePlane = true, Form = SurfaceForm.Polynomial, FormDegree = 2 }));
                Assert.AreEqual(Status.InvalidArgument, error.Status);
                StringAssert.Contains("remove_plane", error.Message);
            }
        }

        [Test]
        public void WriteAnalysisWritesTheJsonThePlotsAndTheHapticCard()
        {
            string folder = TestData.ScratchPath();
            try
            {
                using (var capture = Capture.Open(TestData.Sample))
                using (var reconstruction = capture.Reconstruct())
                {
                    reconstruction.Texture.WriteAnalysis(folder, null, new AnalysisExportOptions { SpeedMmS = 40.0 });
                    foreach (string file in new[] { "analysis.json", "haptic.json", "histograms.png", "abbott_firestone.png",
                                 "radial_psd.png", "psd.png", "fft_magnitude.png", "haptic.png" })
                    {
                        Assert.IsTrue(File.Exists(Path.Combine(folder, file)), file);
                    }
                    StringAssert.Contains("\"speed_mm_s\": 40.0", File.ReadAllText(Path.Combine(folder, "haptic.json")));
                    var error = Assert.Throws<MicroTextureException>(() => reconstruction.Texture.WriteAnalysis(folder));
                    Assert.AreEqual(Status.OutputExists, error.Status);
                    error = Assert.Throws<MicroTextureException>(() => reconstruction.Texture.WriteAnalysis(folder, null,
                        new AnalysisExportOptions { SpeedMmS = -1.0, Replace = true }));
                    Assert.AreEqual(Status.Parameter, error.Status);
                    StringAssert.Contains("speed_mm_s", error.Message);
                }
            }
            finally
            {
                if (Directory.Exists(folder))
                {
                    Directory.Delete(folder, true);
                }
            }
        }
    }
}
