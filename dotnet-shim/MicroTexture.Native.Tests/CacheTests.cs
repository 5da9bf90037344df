// Outputs cached by the key of their inputs: what a reopened Grasshopper definition relies on.
using System.Collections.Generic;
using System.IO;
using System.Linq;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class CacheTests
    {
        /// <summary>Each file under root with its size and modification time.</summary>
        private static Dictionary<string, string> Snapshot(string root) =>
            Directory.GetFiles(root, "*", SearchOption.AllDirectories)
                .ToDictionary(path => path, path => new FileInfo(path).Length + " " + File.GetLastWriteTimeUtc(path).Ticks);

        [Test]
        public void ASecondIdenticalSolveWritesNothing()
        {
            string root = TestData.ScratchPath();
            try
            {
                var request = new ReconstructRequest
                {
                    CaptureFolder = TestData.Sample,
                    CacheRoot = root,
                    Mesh = new MeshOptions { Step = 8 },
                };
                string folder;
                using (var first = request.Run())
                {
                    Assert.IsFalse(first.ReusedOutputs);
                    folder = first.OutputFolder;
                    Assert.IsTrue(File.Exists(first.MapPath("height.png")));
                    Assert.IsFalse(File.Exists(first.MapPath("mesh.obj")), "mesh files are written only when asked for");
                }
                Dictionary<string, string> written = Snapshot(root);

                using (var second = request.Run())
                {
                    Assert.IsTrue(second.ReusedOutputs);
                    Assert.AreEqual(folder, second.OutputFolder);
                    Assert.AreEqual(640 * 480, second.Reconstruction.Texture.CopyHeightMm().Length);
                }
                CollectionAssert.AreEquivalent(written, Snapshot(root), "the second solve changed files");

                // Any other option is another set of outputs, beside the first.
                request.Options.Integration = Integration.FrankotChellappa;
                using (var other = request.Run())
                {
                    Assert.IsFalse(other.ReusedOutputs);
                    Assert.AreNotEqual(folder, other.OutputFolder);
                }
                Assert.IsFalse(ReconstructRequest.DefaultCacheRoot.StartsWith(Path.GetFullPath(TestData.Sample)),
                    "the default output folder is not inside the capture");
            }
            finally
            {
                if (Directory.Exists(root))
                {
                    Directory.Delete(root, true);
                }
            }
        }

        [Test]
        public void AnOutputFolderOfOtherInputsIsReplacedOnlyWhenAsked()
        {
            string folder = TestData.ScratchPath();
            try
            {
                var request = new ReconstructRequest
                {
                    CaptureFolder = TestData.Sample,
                    OutputFolder = folder,
                    Mesh = new MeshOptions { Step = 8 },
                };
                request.Run().Dispose();
                request.Options.RemovePlane = true;
                var error = Assert.Throws<MicroTextureException>(() => request.Run());
                Assert.AreEqual(Status.OutputExists, error.Status);
                request.Replace = true;
                using (var replaced = request.Run())
                {
                    Assert.IsFalse(replaced.ReusedOutputs);
                }
                request.Replace = false;
                using (var reused = request.Run())
                {
                    Assert.IsTrue(reused.ReusedOutputs, "the replaced outputs carry the new key");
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
