// Each component alone in the simulated Grasshopper, against truth it does not compute: the CLI's
// outputs of the same inputs (test-data.sh), unit conversions, Rhino's materials, the thread Rhino
// objects are made on.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.IO;
using System.Linq;
using System.Text.RegularExpressions;
using Grasshopper.Kernel;
using Grasshopper.Kernel.Types;
using MicroTexture.Grasshopper.Components;
using MicroTexture.Native;
using MicroTexture.Native.Tests;
using NUnit.Framework;
using Rhino;
using TextureType = Rhino.DocObjects.TextureType;
using Rhino.Geometry;
using SdkSimulation.RhinoCommon;

namespace MicroTexture.Grasshopper.Tests
{
    [TestFixture]
    public class ComponentTests
    {
        /// <summary>A number of the CLI's report.json (the analysis of its reconstruction).</summary>
        private static double CliReport(string name)
        {
            string report = File.ReadAllText(Path.Combine(TestData.CliOutput, "report.json"));
            Match match = Regex.Match(report, "\"" + name + "\":\\s*(-?[0-9.eE+-]+)");
            Assert.IsTrue(match.Success, "report.json has " + name);
            return double.Parse(match.Groups[1].Value, CultureInfo.InvariantCulture);
        }

        [Test]
        public void ReconstructWritesOnceShowsProgressAndTheCliMaps()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                ReconstructComponent reconstruct = Definitions.Reconstruct(canvas, scratch.Path("maps"));
                canvas.Solve();
                var messages = new HashSet<string>();
                int repaints = canvas.Document.Repaints;
                canvas.Until(() =>
                {
                    if (reconstruct.Message != null)
                    {
                        messages.Add(reconstruct.Message);
                    }
                    return canvas.Idle;
                }, 60, "the reconstruction");
                canvas.Settle();
                Canvas.AssertClean(reconstruct);
                Assert.IsTrue(messages.Any(m => m.EndsWith(" %", StringComparison.Ordinal)), "the message showed the running stage: " + string.Join(" | ", messages));
                Assert.Greater(canvas.Document.Repaints, repaints, "progress repaints the canvas (OnDisplayExpired(true))");
                Assert.AreEqual("outputs written", reconstruct.Message);
                foreach (string map in new[] { "normals.png", "albedo.png", "height.png" })
                {
                    CollectionAssert.AreEqual(File.ReadAllBytes(Path.Combine(TestData.CliOutput, map)), File.ReadAllBytes(scratch.Path("maps", map)),
                        map + " is the CLI's");
                }
                Assert.AreEqual(scratch.Path("maps", "height.png"), Canvas.Value<string>(reconstruct, 4));
            }
        }

        [Test]
        public void HeightMeshIsInModelUnitsOnItsPlane()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas(UnitSystem.Meters))
            {
                ReconstructComponent reconstruct = Definitions.Reconstruct(canvas, scratch.Path("maps"));
                var mesh = canvas.Add(new HeightMeshComponent());
                Canvas.Wire(reconstruct, 0, mesh, 0);
                Canvas.Set(mesh, 1, 1);
                Canvas.Set(mesh, 4, Definitions.PlaneAt(2.0));
                canvas.Solve();
                canvas.Settle();
                Canvas.AssertClean(mesh);
                Point3d[] points = Canvas.Value<Mesh>(mesh, 0).Vertices.ToPoint3dArray();
                double width = points.Max(p => p.X) - points.Min(p => p.X);
                // 640 pixels of 0.015 mm, the outer vertices at pixel centres: (640 - 1) × 0.015 mm, in metres.
                Assert.AreEqual(639 * 0.015 / 1000, width, 4 * 0.015 / 1000, "the scan's width in metres");
                Assert.AreEqual(2.0, (points.Max(p => p.X) + points.Min(p => p.X)) / 2, 1e-4, "centred on the plane's origin");
                using (Texture texture = Texture.Open(TestData.CliOutput))
                {
                    Assert.AreEqual((texture.HeightMaxMm - texture.HeightMinMm) / 1000, points.Max(p => p.Z) - points.Min(p => p.Z), 1e-6, "heights in metres");
                }
            }
        }

        [Test]
        public void TextureStatsAreTheClisAnalysis()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                var stats = Definitions.Fed(canvas, scratch.Path("maps"), new TextureStatsComponent(), out ReconstructComponent reconstruct);
                Canvas.AssertClean(stats);
                foreach (string name in new[] { "Sa_um", "Sq_um", "Ssk", "Sku", "Sdq" })
                {
                    int output = 5 + Array.IndexOf(TextureStatsComponent.FirstOutputs, name);
                    Assert.AreEqual(stats.Params.Output[output].Name, name);
                    Assert.AreEqual(CliReport(name), Canvas.Value<double>(stats, output), 1e-9 * Math.Abs(CliReport(name)) + 1e-12, name);
                }
            }
        }

        [Test]
        public void ScanMaterialIsRhinosPhysicallyBasedMaterialWithNothingLeftUndisposed()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas(UnitSystem.Centimeters))
            {
                ReconstructComponent reconstruct = Definitions.ReconstructWithReflectance(canvas, scratch.Path("maps"));
                var material = canvas.Add(new DisplacementMapComponent());
                Canvas.Wire(reconstruct, 0, material, 0);
                canvas.Solve();
                canvas.Settle();
                for (int k = 0; k < 5; ++k)
                {
                    canvas.Document.NewSolution(true);
                    canvas.Settle();
                }
                Canvas.AssertClean(material);
                var render = Canvas.Value<GH_Material>(material, 3);
                Assert.IsNotNull(render, "Material is a GH_Material, not a wrapped object: " + Canvas.Output(material, 3).FirstOrDefault()?.GetType().Name);
                Assert.IsTrue(render.IsPhysicallyBased, "a physically based render material");
                string maps = scratch.Path("maps");
                Assert.AreEqual(Path.Combine(maps, "albedo.png"), render.RenderSlots[TextureType.PBR_BaseColor], "albedo as base colour");
                Assert.AreEqual(Path.Combine(maps, "normals.png"), render.RenderSlots[TextureType.Bump], "the normal map in the Bump / Normal slot");
                Assert.AreEqual(Path.Combine(maps, "height.png"), render.RenderSlots[TextureType.PBR_Displacement], "height as displacement");
                Assert.AreEqual(Path.Combine(maps, "roughness.png"), render.RenderSlots[TextureType.PBR_Roughness], "the measured roughness in the roughness slot");
                Assert.AreEqual(Path.Combine(maps, "specular.png"), render.RenderSlots[TextureType.PBR_Specular], "the measured specular in the specular slot");
                var preview = Canvas.Value<GH_Material>(material, 4);
                Assert.AreEqual(Path.Combine(maps, "albedo.png"), preview.DisplayBitmap);
                Assert.AreEqual(Path.Combine(maps, "height.png"), preview.DisplayBump, "the display material's bump is the height, not the normal map");
                using (Texture texture = Texture.Open(TestData.CliOutput))
                {
                    Assert.AreEqual(texture.HeightMinMm / 10, Canvas.Value<double>(material, 1), 1e-9, "black in cm");
                    Assert.AreEqual(texture.HeightMaxMm / 10, Canvas.Value<double>(material, 2), 1e-9, "white in cm");
                }
                Assert.AreSame(render, Canvas.Value<GH_Material>(material, 3), "made once per result, not per solution");
                foreach (string type in new[] { "Material", "Texture", "RenderMaterial", "DisplayMaterial" })
                {
                    Assert.AreEqual(0, Disposables.Live(type), type + "s left undisposed");
                }

                // A folder without a roughness map (a texture without specular maps): none in the
                // material.
                File.Delete(Path.Combine(maps, "roughness.png"));
                File.Delete(Path.Combine(maps, "specular.png"));
                var folder = canvas.Add(new DisplacementMapComponent());
                Canvas.Set(folder, 0, new TextureGoo(RemixedTexture.FromFolder(maps, "maps without roughness")));
                folder.ExpireSolution(true);
                canvas.Settle();
                Canvas.AssertClean(folder);
                Assert.IsFalse(Canvas.Value<GH_Material>(folder, 3).RenderSlots.ContainsKey(TextureType.PBR_Roughness), "no roughness map in the folder, none in the material");
                Assert.IsFalse(Canvas.Value<GH_Material>(folder, 3).RenderSlots.ContainsKey(TextureType.PBR_Specular), "no specular map in the folder, none in the material");
            }
        }

        [Test]
        public void RenderTimeDisplacementRunsOffTheUiThreadAndItsTextureIsDisposed()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                ReconstructComponent reconstruct = Definitions.Reconstruct(canvas, scratch.Path("maps"));
                var displace = canvas.Add(new DisplaceComponent());
                Canvas.Wire(reconstruct, 0, displace, 0);
                Canvas.Set(displace, 1, Definitions.Box(20));
                Canvas.Set(displace, 4, 5.0);
                Canvas.Set(displace, 10, true);
                int ui = System.Threading.Thread.CurrentThread.ManagedThreadId;
                while (Mesh.WithDisplacementCalls.TryTake(out int unused))
                {
                }
                canvas.Solve();
                canvas.Settle();
                Canvas.AssertClean(displace);
                Assert.IsInstanceOf<GH_ObjectWrapper>(Canvas.Output(displace, 2)[0]);
                Assert.IsInstanceOf<MeshDisplacementInfo>(((GH_ObjectWrapper)Canvas.Output(displace, 2)[0]).Value);
                Assert.IsNotNull(Canvas.Value<Mesh>(displace, 0), "Rhino's displaced preview");
                CollectionAssert.IsNotEmpty(Mesh.WithDisplacementCalls);
                CollectionAssert.DoesNotContain(Mesh.WithDisplacementCalls, ui, "Mesh.WithDisplacement runs off the UI thread");
                Assert.AreEqual(1, Disposables.Live("RenderTexture"), "one render texture, for the result shown");
                Assert.AreEqual(0, Disposables.Live("SimulatedTexture"));
                Canvas.Set(displace, 4, 6.0);
                displace.ExpireSolution(true);
                canvas.Settle();
                Assert.AreEqual(1, Disposables.Live("RenderTexture"), "the result no longer shown disposed its texture");
                canvas.Document.RemoveObject(displace);
                canvas.Settle();
                Assert.AreEqual(0, Disposables.Live("RenderTexture"), "removing the component disposes the last");
            }
        }

        [Test]
        public void DisplaceKeysTheDesignByItsContent()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                ReconstructComponent reconstruct = Definitions.Reconstruct(canvas, scratch.Path("maps"));
                var displace = canvas.Add(new DisplaceComponent());
                Canvas.Wire(reconstruct, 0, displace, 0);
                Canvas.Set(displace, 1, Definitions.Box(20));
                Canvas.Set(displace, 7, 20000);
                canvas.Solve();
                canvas.Settle();
                Canvas.AssertClean(displace);
                int started = Definitions.Work(displace).JobsStarted;
                StringAssert.Contains("triangles after", Canvas.Value<string>(displace, 1));
                // An equal mesh (another instance: a recompute upstream) is the same design.
                Canvas.Set(displace, 1, Definitions.Box(20));
                displace.ExpireSolution(true);
                canvas.Settle();
                Assert.AreEqual(started, Definitions.Work(displace).JobsStarted, "no new job for an equal design");
                Canvas.Set(displace, 1, Definitions.Box(21));
                displace.ExpireSolution(true);
                canvas.Settle();
                Assert.AreEqual(started + 1, Definitions.Work(displace).JobsStarted, "a new job for another design");
            }
        }

        [Test]
        public void PrintSolidsVolumeIsTheClis()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                // As test-data.sh's `microtexture print --scale 5 --base-mm 2` (error 5 µm, no nozzle).
                var print = Definitions.Fed(canvas, scratch.Path("maps"), new PrintSolidComponent(), out ReconstructComponent reconstruct);
                Canvas.AssertClean(print);
                string report = File.ReadAllText(Path.Combine(TestData.Remix, "solid.json"));
                double volume = double.Parse(Regex.Match(report, "\"volume_mm3\":\\s*([0-9.eE+-]+)").Groups[1].Value, CultureInfo.InvariantCulture);
                Assert.AreEqual(volume, Canvas.Value<double>(print, 1), 1e-9 * volume, "the CLI's volume (solid.json)");
            }
        }

        [Test]
        public void LibraryComponentsSeeWhatTheCliLists()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                string library = Definitions.LibraryCopy(scratch.Folder);
                var browse = canvas.Add(new LibraryBrowseComponent());
                Canvas.Set(browse, 0, library);
                var similar = canvas.Add(new FindSimilarComponent());
                Canvas.Set(similar, 0, new TextureGoo(RemixedTexture.FromFolder(TestData.CliOutput, "the CLI's reconstruction")));
                Canvas.Set(similar, 1, library);
                Canvas.Set(similar, 2, 2);
                canvas.Solve();
                canvas.Settle();
                Canvas.AssertClean(browse);
                Canvas.AssertClean(similar);
                string list = File.ReadAllText(Path.Combine(TestData.Library, "list.json"));
                List<string> listed = Regex.Matches(list, "\"name\":\\s*\"([^\"]*)\"").Cast<Match>().Select(m => m.Groups[1].Value).OrderBy(n => n, StringComparer.Ordinal).ToList();
                CollectionAssert.AreEqual(listed, Canvas.Output(browse, 0).Select(g => g.ToString()));
                CollectionAssert.AllItemsAreInstancesOfType(Canvas.Output(browse, 5), typeof(TextureGoo));
                string search = File.ReadAllText(Path.Combine(TestData.Library, "search.json"));
                List<string> found = Regex.Matches(search, "\"name\":\\s*\"([^\"]*)\"").Cast<Match>().Select(m => m.Groups[1].Value).ToList();
                CollectionAssert.AreEqual(found, Canvas.Output(similar, 0).Select(g => g.ToString()), "search --like --k 2 finds these, nearest first");
            }
        }

        [Test]
        public void AnItemsFailureStaysOnItsItem()
        {
            using (var scratch = new Scratch())
            using (var canvas = new Canvas())
            {
                var reconstruct = canvas.Add(new ReconstructComponent());
                Canvas.Set(reconstruct, 0, scratch.Path("no-capture"), TestData.Sample);
                Canvas.Set(reconstruct, 2, scratch.Path("a"), scratch.Path("b"));
                canvas.Solve();
                canvas.Settle();
                List<IGH_Goo> folders = Canvas.Output(reconstruct, 1);
                Assert.AreEqual(2, folders.Count);
                Assert.IsNull(folders[0], "the failing item's outputs are empty");
                Assert.AreEqual(scratch.Path("b"), folders[1].ToString(), "the second item keeps its place");
                StringAssert.StartsWith("item 0: ", reconstruct.RuntimeMessages(GH_RuntimeMessageLevel.Error).Single());
                StringAssert.Contains("no-capture", reconstruct.RuntimeMessages(GH_RuntimeMessageLevel.Error).Single(), "the error names the folder");
            }
        }
    }
}
