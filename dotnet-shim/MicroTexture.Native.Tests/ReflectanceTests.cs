// The measured reflectance through the wrapper: a reconstruction with ReconstructOptions.Reflectance
// has the maps the CLI's `reconstruct --reflectance` wrote for the same capture, bit for bit; one
// without has none, and asking for them names what is missing.
using System;
using System.IO;
using System.Linq;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class ReflectanceTests
    {
        private static string Capture => Path.Combine(TestData.Reflectance, "capture");
        private static string CliTexture => Path.Combine(TestData.Reflectance, "texture");

        private static int Differing(float[] a, float[] b)
        {
            Assert.AreEqual(a.Length, b.Length, "lengths");
            return Enumerable.Range(0, a.Length)
                .Count(i => BitConverter.ToInt32(BitConverter.GetBytes(a[i]), 0) != BitConverter.ToInt32(BitConverter.GetBytes(b[i]), 0));
        }

        [Test]
        public void FittedMapsAreTheClisAndTheGlossyCaptureShowsItsLobe()
        {
            using (var capture = MicroTexture.Native.Capture.Open(Capture))
            using (var reconstruction = capture.Reconstruct(new ReconstructOptions { Reflectance = true }))
            using (var cli = Texture.Open(CliTexture))
            {
                Texture texture = reconstruction.Texture;
                Assert.IsTrue(texture.HasReflectance, "a fitted texture has the maps");
                Assert.IsTrue(texture.HasReflectanceConfidence, "and the fit's confidence");
                Assert.IsTrue(cli.HasReflectance, "the CLI's folder is read back with its maps (reflectance.tiff)");
                foreach (ReflectanceMap map in new[] { ReflectanceMap.Roughness, ReflectanceMap.Specular, ReflectanceMap.Confidence })
                {
                    float[] ours = texture.CopyReflectance(map);
                    Assert.AreEqual(texture.Width * texture.Height, ours.Length);
                    Assert.AreEqual(0, Differing(ours, cli.CopyReflectance(map)), map + " values differing from the CLI's");
                }
                // The base colour: the fitted diffuse albedo, within half an 8-bit sRGB step of the
                // CLI's albedo.png (at most 0.0047 in linear units, at white).
                float[] albedo = texture.CopyAlbedo(), written = cli.CopyAlbedo();
                Assert.AreEqual(written.Length, albedo.Length);
                Assert.LessOrEqual(Enumerable.Range(0, albedo.Length).Max(i => Math.Abs(albedo[i] - written[i])), 0.0048f,
                    "the base colour differs from the CLI's albedo.png by more than its quantisation");
                // A highlight of strength 0.3: not the matte fallback (F₀ 0, roughness 1) — a lobe
                // nearly everywhere, smoother than matte. (How close to the truth: tests/relighting.rs.)
                float[] specular = texture.CopyReflectance(ReflectanceMap.Specular);
                float[] roughness = texture.CopyReflectance(ReflectanceMap.Roughness);
                Assert.GreaterOrEqual(specular.Count(f => f > 0f), 0.9 * specular.Length, "F₀ > 0 where the lobe is applied");
                float median = roughness.OrderBy(r => r).ElementAt(roughness.Length / 2);
                Assert.Less(median, 0.95f, "the glossy capture's median roughness");
            }
        }

        [Test]
        public void WithoutTheFitThereAreNoMapsAndAskingNamesWhatIsMissing()
        {
            using (var capture = MicroTexture.Native.Capture.Open(Capture))
            using (var reconstruction = capture.Reconstruct())
            {
                Texture texture = reconstruction.Texture;
                Assert.IsFalse(texture.HasReflectance, "the default reconstruction does not fit the reflectance");
                Assert.IsFalse(texture.HasReflectanceConfidence);
                var error = Assert.Throws<MicroTextureException>(() => texture.CopyReflectance(ReflectanceMap.Roughness));
                StringAssert.Contains("no reflectance map", error.Message);
                Assert.Throws<MicroTextureException>(() => texture.CopyReflectance((ReflectanceMap)7));
            }
        }
    }
}
