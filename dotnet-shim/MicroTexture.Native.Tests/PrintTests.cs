// Printable solids through the wrapper against the CLI's: `microtexture print` (run by
// test-mono.sh on the CLI's reconstruction at 5:1 on a 2 mm base) and Texture.PrintSolid with the
// same options write the same 3MF byte for byte, with a report beside it; the solid's numbers are those of a
// closed box of the field's size; misuse is named.
using System;
using System.IO;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class PrintTests
    {
        [Test]
        public void ASolidIsWhatTheCliPrints()
        {
            string folder = TestData.ScratchPath();
            Directory.CreateDirectory(folder);
            try
            {
                using (var texture = Texture.Open(TestData.CliOutput))
                using (Solid solid = texture.PrintSolid(new PrintOptions { Scale = 5, BaseMm = 2 }))
                {
                    string model = Path.Combine(folder, "solid.3mf"), report = Path.Combine(folder, "solid.json");
                    solid.Write(model, report);
                    CollectionAssert.AreEqual(File.ReadAllBytes(Path.Combine(TestData.Remix, "solid.3mf")), File.ReadAllBytes(model));
                    StringAssert.Contains("\"format\": \"microtexture-print/1\"", File.ReadAllText(report));
                    // x, y: 5 × the field's pixel-centre rectangle; z: at least the base.
                    Assert.AreEqual(5 * (texture.Width - 1) * texture.PixelSizeMm, solid.ExtentsMm[0], 1e-3);
                    Assert.AreEqual(5 * (texture.Height - 1) * texture.PixelSizeMm, solid.ExtentsMm[1], 1e-3);
                    Assert.Greater(solid.ExtentsMm[2], 2.0);
                    Assert.Greater(solid.VolumeMm3, solid.ExtentsMm[0] * solid.ExtentsMm[1] * 2.0);
                    Assert.LessOrEqual(solid.DeviationUm, 5.0);
                    Assert.Greater(solid.Mesh.TriangleCount, solid.TopTriangles);
                    var error = Assert.Throws<MicroTextureException>(() => solid.Write(model));
                    Assert.AreEqual(Status.OutputExists, error.Status);
                    error = Assert.Throws<MicroTextureException>(() => solid.Write(Path.Combine(folder, "solid.obj")));
                    StringAssert.Contains("`out`", error.Message);
                }
            }
            finally
            {
                Directory.Delete(folder, true);
            }
        }

        [Test]
        public void MisuseIsNamed()
        {
            using (var texture = Texture.Open(TestData.CliOutput))
            {
                var error = Assert.Throws<MicroTextureException>(() => texture.PrintSolid(new PrintOptions { Scale = -5 }));
                Assert.AreEqual(Status.Parameter, error.Status);
                StringAssert.Contains("`options.scale`", error.Message);
                error = Assert.Throws<MicroTextureException>(() => texture.PrintSolid(new PrintOptions { NozzleMm = -1 }));
                StringAssert.Contains("`options.nozzle_mm`", error.Message);
                Assert.Throws<ArgumentOutOfRangeException>(() => texture.PrintSolid(new PrintOptions { MaxTriangles = -1 }));
            }
        }
    }
}
