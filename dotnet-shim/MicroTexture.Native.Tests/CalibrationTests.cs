// The calibrations through the wrapper against the CLI's calibrations of the same rendered
// captures (dotnet-shim/calibration-inputs.sh): the same files, byte for byte, and the same
// refusals.
using System;
using System.IO;
using System.Linq;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class CalibrationTests
    {
        private static string Input(string name) => Path.Combine(TestData.Calibration, name);
        private static string Cli(string name) => Path.Combine(TestData.Calibration, "cli", name);

        private static readonly DeviceDescription RingDevice =
            new DeviceDescription { PixelSizeMm = 0.03, Encoding = CaptureEncoding.Srgb, Dark = "dark.png" };

        private static string[] Balls => Enumerable.Range(0, 4).Select(k => Input("ball_" + k)).ToArray();

        private static void AssertSameFile(string expected, string actual) =>
            CollectionAssert.AreEqual(File.ReadAllBytes(expected), File.ReadAllBytes(actual),
                actual + " differs from the CLI's " + expected);

        private static void InScratch(Action<string> test)
        {
            string scratch = TestData.ScratchPath();
            Directory.CreateDirectory(scratch);
            try
            {
                test(scratch);
            }
            finally
            {
                Directory.Delete(scratch, true);
            }
        }

        [Test]
        public void LightsRingAndFlatFieldEqualTheClis() => InScratch(scratch =>
        {
            string lights = Path.Combine(scratch, "lights.json"), lightsProfile = Path.Combine(scratch, "lights-profile.json");
            var linear = new DeviceDescription { PixelSizeMm = 0.03, Encoding = CaptureEncoding.Linear };
            Assert.AreEqual(lights, Calibration.CalibrateLights(Input("distant"), lights, profile: lightsProfile, device: linear));
            AssertSameFile(Cli("lights.json"), lights);
            AssertSameFile(Cli("lights-profile.json"), lightsProfile);

            string profile = Path.Combine(scratch, "profile.json");
            string details = Calibration.CalibrateRing(Balls, 6.0, profile, RingDevice);
            Assert.AreEqual(Path.Combine(scratch, "calibration.json"), details, "the details go beside the profile");
            AssertSameFile(Cli("profile.json"), profile);
            AssertSameFile(Cli("calibration.json"), details);

            string flat = Path.Combine(scratch, "flat.json");
            Calibration.CalibrateFlat(Input("white"), profile, flat);
            AssertSameFile(Cli("flat.json"), flat);
            Calibration.CalibrateFlatInPlace(Input("white"), profile);
            AssertSameFile(Cli("flat.json"), profile);
            CollectionAssert.AreEquivalent(new[] { "lights.json", "lights-profile.json", "profile.json", "calibration.json", "flat.json" },
                Directory.GetFiles(scratch).Select(Path.GetFileName), "only the named files are written");
        });

        [Test]
        public void RefusalsNameWhatIsWrongAndWriteNothing() => InScratch(scratch =>
        {
            string profile = Path.Combine(scratch, "profile.json");
            var error = Assert.Throws<MicroTextureException>(() => Calibration.CalibrateRing(Balls.Take(1).ToList(), 6.0, profile, RingDevice));
            Assert.AreEqual(Status.Parameter, error.Status);
            StringAssert.Contains("2 or more places", error.Message);
            error = Assert.Throws<MicroTextureException>(() => Calibration.CalibrateRing(Balls, 6.0, profile,
                new DeviceDescription { Dark = "dark.png" }));
            Assert.AreEqual(Status.Parameter, error.Status);
            StringAssert.Contains("invalid pixel_size_mm: 0 mm", error.Message);
            error = Assert.Throws<MicroTextureException>(() => Calibration.CalibrateLights(Input("distant"),
                Path.Combine(scratch, "c.json"), profile: profile, device: new DeviceDescription { PixelSizeMm = 0.03, Encoding = CaptureEncoding.FromCapture }));
            Assert.AreEqual(Status.InvalidArgument, error.Status);
            StringAssert.Contains("`device.encoding` is 0", error.Message);
            Assert.IsEmpty(Directory.GetFiles(scratch));

            // An existing output is replaced only when asked; a profile only rewritten in place.
            File.WriteAllText(profile, "mine");
            error = Assert.Throws<MicroTextureException>(() => Calibration.CalibrateFlat(Input("white"), Cli("profile.json"), profile));
            Assert.AreEqual(Status.OutputExists, error.Status);
            StringAssert.Contains(profile + ": already exists", error.Message);
            Assert.AreEqual("mine", File.ReadAllText(profile));
            Calibration.CalibrateFlat(Input("white"), Cli("profile.json"), profile, replace: true);
            AssertSameFile(Cli("flat.json"), profile);
            Assert.Throws<ArgumentNullException>(() => Calibration.CalibrateFlat(Input("white"), Cli("profile.json"), null));
            error = Assert.Throws<MicroTextureException>(() => Calibration.CalibrateFlatInPlace(Input("white"), profile, 9));
            Assert.AreEqual(Status.Parameter, error.Status);
            StringAssert.Contains("flat-field degree: 9 given", error.Message);
            AssertSameFile(Cli("flat.json"), profile);
        });
    }
}
