// Every background component in the simulated Grasshopper, as a designer meets it: an input
// changed while a job runs shows the new result within 2 s; ten changes within a second (a slider
// drag) show exactly the last one and cancel every earlier job; 100 such changes leave the native
// memory of textures and reconstructions where it was (MicroTexture.Native.NativeMemory: what the
// library reports for each live handle).
using System;
using System.Collections.Generic;
using System.Diagnostics;
using System.IO;
using System.Linq;
using Grasshopper.Kernel;
using Grasshopper.Kernel.Special;
using Grasshopper.Kernel.Types;
using MicroTexture.Grasshopper.Components;
using MicroTexture.Native;
using MicroTexture.Native.Tests;
using NUnit.Framework;
using Rhino.Geometry;

namespace MicroTexture.Grasshopper.Tests
{
    [TestFixture]
    public class BackgroundTests
    {
        /// <summary>A component wired for a test: Apply(i) gives its varied input its i-th value
        /// (and solves, as a slider, a panel edit or a button press does); Shows(i) tells whether
        /// its outputs are those of value i.</summary>
        private sealed class Setup
        {
            internal GH_Component Component;
            internal Action<int> Apply;
            internal Func<int, bool> Shows;
        }

        private static Action<int> Changes(GH_Component component, int input, Func<int, object> value) => i =>
        {
            Canvas.Set(component, input, value(i));
            component.ExpireSolution(true);
        };

        private static Action<int> Presses(Canvas canvas, GH_Component component, int input, Func<int, object> value, GH_ButtonObject button) => i =>
        {
            Canvas.Set(component, input, value(i));
            canvas.Press(button, 20);
        };

        private static Func<int, bool> PreviewAt(GH_Component component, int output) => i =>
        {
            Mesh mesh = Canvas.Value<Mesh>(component, output);
            return mesh != null && Math.Abs(Definitions.MinX(mesh) - 100 * i) < 20;
        };

        private static ScanGoo Scan(Canvas canvas, Scratch scratch)
        {
            ReconstructComponent reconstruct = Definitions.Reconstruct(canvas, scratch.Path("scan"));
            canvas.Solve();
            canvas.Settle();
            return Definitions.ScanOf(reconstruct);
        }

        private static T WithScan<T>(Canvas canvas, Scratch scratch, T component, int input = 0) where T : GH_Component
        {
            ScanGoo scan = Scan(canvas, scratch);
            canvas.Add(component);
            Canvas.Set(component, input, scan);
            return component;
        }

        private static readonly Dictionary<string, Func<Canvas, Scratch, Setup>> Cases = new Dictionary<string, Func<Canvas, Scratch, Setup>>
        {
            ["Reconstruct"] = (canvas, scratch) =>
            {
                ReconstructComponent c = Definitions.Reconstruct(canvas, scratch.Path("out-0"));
                return new Setup { Component = c, Apply = Changes(c, 2, i => scratch.Path("out-" + i)), Shows = i => Canvas.Value<string>(c, 1) == scratch.Path("out-" + i) };
            },
            ["ScanSample"] = (canvas, scratch) =>
            {
                // 320 × 240: a simulated scan of 640 × 480 takes 2 s by itself (8 LEDs, settle and average frames).
                ScanSampleComponent c = Definitions.ScanSample(canvas, "twill", null, scratch.Path("scan-out"), out GH_ButtonObject button);
                Canvas.Set(c, 7, true);
                return new Setup { Component = c, Apply = Presses(canvas, c, 2, i => scratch.Path("capture-" + i), button), Shows = i => Canvas.Value<string>(c, 0) == scratch.Path("capture-" + i) };
            },
            ["HeightMesh"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new HeightMeshComponent());
                return new Setup { Component = c, Apply = Changes(c, 4, i => Definitions.PlaneAt(100 * i)), Shows = PreviewAt(c, 0) };
            },
            ["TextureStats"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new TextureStatsComponent());
                Func<int, double> lc = i => 0.5 + 0.05 * i;
                return new Setup { Component = c, Apply = Changes(c, 3, i => lc(i)), Shows = i => Canvas.Value<double>(c, 34) == lc(i) };
            },
            ["ScanMaterial"] = (canvas, scratch) =>
            {
                var c = canvas.Add(new DisplacementMapComponent());
                // A different scan each time: the same capture reconstructed into folder i.
                Func<int, ScanGoo> scan = i => new ScanGoo(new Scan(new ReconstructRequest { CaptureFolder = TestData.Sample, OutputFolder = scratch.Path("mat-" + (i % 11)) }, null));
                var scans = Enumerable.Range(0, 11).Select(scan).ToList();
                return new Setup { Component = c, Apply = Changes(c, 0, i => scans[i % 11]), Shows = i => Canvas.Value<string>(c, 0) == Path.Combine(scratch.Path("mat-" + (i % 11)), "height.png") };
            },
            ["Tile"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new TileComponent());
                return new Setup { Component = c, Apply = Changes(c, 3, i => Definitions.PlaneAt(100 * i)), Shows = PreviewAt(c, 1) };
            },
            ["Grow"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new GrowComponent());
                Canvas.Set(c, 1, 6.0);
                Canvas.Set(c, 2, 4.5);
                return new Setup { Component = c, Apply = Changes(c, 7, i => Definitions.PlaneAt(100 * i)), Shows = PreviewAt(c, 1) };
            },
            ["Blend"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new BlendComponent());
                Canvas.Set(c, 1, Canvas.Value<ScanGoo>(canvas.Find<ReconstructComponent>(), 0));
                Func<int, double> t = i => 0.05 + 0.08 * i;
                return new Setup { Component = c, Apply = Changes(c, 2, i => t(i)), Shows = i => (Canvas.Value<TextureGoo>(c, 0)?.Value.Description ?? "").Contains("t " + t(i).ToString("R", System.Globalization.CultureInfo.InvariantCulture) + " ") };
            },
            ["Match"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new MatchComponent());
                Func<int, double> sq = i => 2.0 + 0.5 * i;
                return new Setup { Component = c, Apply = Changes(c, 1, i => sq(i)), Shows = i => Math.Abs(Canvas.Value<double>(c, 2) - sq(i)) < 0.05 * sq(i) };
            },
            ["Displace"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new DisplaceComponent());
                Canvas.Set(c, 1, Definitions.Box(20));
                Canvas.Set(c, 7, 20000);
                Func<int, double> tile = i => 4.0 + 0.5 * i;
                return new Setup { Component = c, Apply = Changes(c, 4, i => tile(i)), Shows = i => (Canvas.Value<string>(c, 1) ?? "").Contains("; tile " + tile(i).ToString("G4", System.Globalization.CultureInfo.InvariantCulture) + " ×") };
            },
            ["PrintSolid"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new PrintSolidComponent());
                Canvas.Set(c, 1, 2.0);
                Canvas.Set(c, 4, 50.0);
                // The preview of a solid 2:1 is about 19 mm wide: planes 100 model units apart tell them apart.
                return new Setup { Component = c, Apply = Changes(c, 9, i => Definitions.PlaneAt(100 * i)), Shows = PreviewAt(c, 0) };
            },
            ["CalibrateLights"] = (canvas, scratch) =>
            {
                var c = canvas.Add(new CalibrateLightsComponent());
                GH_ButtonObject button = canvas.Button();
                Canvas.Wire(button, c, 0);
                Canvas.Set(c, 1, Definitions.Calibration("distant"));
                Canvas.Set(c, 8, true);
                return new Setup { Component = c, Apply = Presses(canvas, c, 3, i => scratch.Path("lights-" + i + ".json"), button), Shows = i => Canvas.Value<string>(c, 0) == scratch.Path("lights-" + i + ".json") };
            },
            ["CalibrateRing"] = (canvas, scratch) =>
            {
                var c = canvas.Add(new CalibrateRingComponent());
                GH_ButtonObject button = canvas.Button();
                Canvas.Wire(button, c, 0);
                Canvas.Set(c, 1, Enumerable.Range(0, 4).Select(k => (object)Definitions.Calibration("ball_" + k)).ToArray());
                Canvas.Set(c, 2, 6.0);
                Canvas.Set(c, 5, 0.03);
                Canvas.Set(c, 7, "dark.png");
                Canvas.Set(c, 8, true);
                return new Setup { Component = c, Apply = Presses(canvas, c, 3, i => scratch.Path("ring-" + i + ".json"), button), Shows = i => Canvas.Value<string>(c, 0) == scratch.Path("ring-" + i + ".json") };
            },
            ["CalibrateFlat"] = (canvas, scratch) =>
            {
                var c = canvas.Add(new CalibrateFlatComponent());
                GH_ButtonObject button = canvas.Button();
                Canvas.Wire(button, c, 0);
                Canvas.Set(c, 1, Definitions.Calibration("white"));
                Canvas.Set(c, 2, Path.Combine(TestData.Calibration, "cli", "profile.json"));
                Canvas.Set(c, 6, true);
                return new Setup { Component = c, Apply = Presses(canvas, c, 3, i => scratch.Path("flat-" + i + ".json"), button), Shows = i => Canvas.Value<string>(c, 0) == scratch.Path("flat-" + i + ".json") };
            },
            ["LibraryAdd"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new LibraryAddComponent());
                GH_ButtonObject button = canvas.Button();
                Canvas.Wire(button, c, 8);
                Canvas.Set(c, 2, "khaki twill");
                // A library of its own for each press: the same scan twice in one is refused.
                Action<int> press = Presses(canvas, c, 1, i => scratch.Path("lib-" + i + "-" + Guid.NewGuid().ToString("N") + ".mtlib"), button);
                return new Setup
                {
                    Component = c,
                    Apply = i =>
                    {
                        Canvas.Set(c, 3, "rec-" + i);
                        press(i);
                    },
                    Shows = i => Canvas.Value<string>(c, 1) == "rec-" + i,
                };
            },
            ["FindSimilar"] = (canvas, scratch) =>
            {
                var c = WithScan(canvas, scratch, new FindSimilarComponent());
                string library = Definitions.LibraryCopy(scratch.Folder);
                Canvas.Set(c, 1, library);
                string folder = Definitions.ScanOf(canvas.Find<ReconstructComponent>()).Value.OutputFolder;
                Func<int, double> weight = i => 0.02 * i;
                var expected = new Dictionary<int, double[]>();
                using (MaterialLibrary open = MaterialLibrary.Open(library))
                {
                    for (int i = 0; i <= 10; ++i)
                    {
                        expected[i] = open.SearchLike(folder, new SearchOptions { K = 5, ColourWeight = weight(i) }).Select(m => m.Distance).ToArray();
                    }
                }
                return new Setup
                {
                    Component = c,
                    Apply = Changes(c, 3, i => weight(i)),
                    Shows = i => Canvas.Output(c, 2).Select(g => g is GH_Number n ? n.Value : double.NaN).SequenceEqual(expected[i]),
                };
            },
            ["LibraryBrowse"] = (canvas, scratch) =>
            {
                var c = canvas.Add(new LibraryBrowseComponent());
                Canvas.Set(c, 0, Definitions.LibraryCopy(scratch.Folder));
                // Each filter lists other records than the one before it.
                string[] filters = { "", "khaki", "sand", "pla", "", "twill", "paper", "print", "", "khaki", "sand" };
                // The CLI's listing (list.json): the records' names and materials.
                var records = System.Text.RegularExpressions.Regex.Matches(File.ReadAllText(Path.Combine(TestData.Library, "list.json")),
                    "\"name\":\\s*\"([^\"]*)\"[^{}]*?\"material\":\\s*\"([^\"]*)\"").Cast<System.Text.RegularExpressions.Match>()
                    .Select(m => new { Name = m.Groups[1].Value, Material = m.Groups[2].Value }).ToList();
                Assert.AreEqual(3, records.Count, "list.json's records");
                return new Setup
                {
                    Component = c,
                    Apply = Changes(c, 1, i => filters[i % filters.Length]),
                    Shows = i => Canvas.Output(c, 0).Select(g => g?.ToString()).SequenceEqual(records
                        .Where(r => r.Material.IndexOf(filters[i % filters.Length], StringComparison.OrdinalIgnoreCase) >= 0)
                        .Select(r => r.Name).OrderBy(n => n, StringComparer.Ordinal)),
                };
            },
        };

        private static IEnumerable<string> Components => Cases.Keys;

        [TestCaseSource(nameof(Components))]
        public void AChangeWhileAJobRunsShowsTheNewResultWithinTwoSeconds(string name)
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                Setup setup = Cases[name](canvas, scratch);
                setup.Apply(0);
                canvas.Settle();
                Assert.IsTrue(setup.Shows(0), name + " shows its first result: " + Canvas.Messages(setup.Component));
                // The job of the first change is held until the second change has come (not
                // disposed: a released job may still be leaving its wait).
                var hold = new System.Threading.ManualResetEventSlim(false);
                BackgroundGate.Hold = hold;
                try
                {
                    setup.Apply(1);
                    Assert.IsTrue(Definitions.Work(setup.Component).Running, name + "'s job runs");
                    setup.Apply(2);
                }
                finally
                {
                    BackgroundGate.Hold = null;
                    hold.Set();
                }
                TimeSpan shown = canvas.Until(() => setup.Shows(2), 10, name + " to show the new result");
                Definitions.Measured("latency " + name + ": " + shown.TotalMilliseconds.ToString("0") + " ms from the change to the new result (a job running)");
                Assert.Less(shown.TotalSeconds, 2.0, name + ": the new result within 2 s");
                canvas.Settle();
                Assert.IsTrue(setup.Shows(2), name + " still shows the last result");
                Assert.AreEqual("", string.Join("; ", setup.Component.RuntimeMessages(GH_RuntimeMessageLevel.Error)), name + "'s errors");
            }
        }

        [TestCaseSource(nameof(Components))]
        public void TenChangesWithinASecondShowTheLastAndCancelEveryEarlierJob(string name)
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                Setup setup = Cases[name](canvas, scratch);
                setup.Apply(0);
                canvas.Settle();
                IBackgroundWork work = Definitions.Work(setup.Component);
                int started = work.JobsStarted, dropped = work.JobsDropped;
                var clock = Stopwatch.StartNew();
                for (int i = 1; i <= 10; ++i)
                {
                    setup.Apply(i);
                    canvas.Wait(50);
                }
                Assert.Less(clock.Elapsed.TotalSeconds, 1.0, "ten changes within a second");
                canvas.Settle();
                Assert.IsTrue(setup.Shows(10), name + " shows the last change's result: " + Canvas.Messages(setup.Component));
                Assert.IsFalse(setup.Shows(9), name + " shows only the last");
                Assert.AreEqual(10, work.JobsStarted - started, name + ": one job per change");
                // The first result, then the first nine changes' jobs: every one but the last dropped.
                Assert.AreEqual(10, work.JobsDropped - dropped, name + ": every earlier job cancelled");
                Assert.AreEqual("", string.Join("; ", setup.Component.RuntimeMessages(GH_RuntimeMessageLevel.Error)), name + "'s errors");
                Definitions.Measured("drag " + name + ": 10 changes, " + (work.JobsDropped - dropped) + " jobs cancelled ("
                    + work.JobsSkipped + " before they ran), the last result shown");
            }
        }

        [TestCaseSource(nameof(Components))]
        public void NativeMemoryStaysFlatOverAHundredDrags(string name)
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                Setup setup = Cases[name](canvas, scratch);
                setup.Apply(0);
                canvas.Settle();
                long before = NativeMemory.LiveBytes, residentBefore = TestData.ResidentBytes();
                for (int drag = 1; drag <= 100; ++drag)
                {
                    setup.Apply(1 + drag % 10);
                    canvas.Wait(5);
                }
                // Back to the first value: the same result as at the start.
                setup.Apply(0);
                canvas.Settle();
                Assert.IsTrue(setup.Shows(0), name + " shows the result of its input: " + Canvas.Messages(setup.Component));
                long after = NativeMemory.LiveBytes, residentAfter = TestData.ResidentBytes();
                Definitions.Measured("memory " + name + ": native " + Definitions.Mb(before) + " before 100 drags, " + Definitions.Mb(after)
                    + " after (resident " + Definitions.Mb(residentBefore) + " → " + Definitions.Mb(residentAfter) + ")");
                Assert.LessOrEqual(after, before, name + ": the native memory of textures and reconstructions is what it was");
            }
        }
    }
}
