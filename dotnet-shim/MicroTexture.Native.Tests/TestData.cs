// What the tests share: the environment that dotnet-shim/test-mono.sh sets (the shipped sample,
// MT_SAMPLE, the folder where the CLI reconstructed it, MT_CLI_OUTPUT, calibration inputs with the
// CLI's calibrations of them, MT_CALIBRATION, the CLI's remixes and displacement, MT_REMIX, the
// sample designs, MT_DESIGNS, the CLI's material library, MT_LIBRARY, and a glossy capture with
// the CLI's reflectance fit of it, MT_REFLECTANCE), scratch folders and the process's resident memory.
using System;
using System.IO;
using System.Linq;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    internal static class TestData
    {
        internal static string Sample => Required("MT_SAMPLE");
        internal static string CliOutput => Required("MT_CLI_OUTPUT");
        /// <summary>Chrome-ball and white-card captures rendered by the CLI (ball_0 … ball_3, distant,
        /// white) and the CLI's calibrations of them (cli/).</summary>
        internal static string Calibration => Required("MT_CALIBRATION");
        /// <summary>The CLI's remixes of CliOutput: grow 6x4.5 mm seed 7 by random-phase, quilting
        /// and by-example (one folder each), match --sq-um 5 --ssk -0.3 (match/), its print at 5:1
        /// (solid.3mf, solid.json) and the displaced sample box (box-displaced.stl).</summary>
        internal static string Remix => Required("MT_REMIX");
        /// <summary>samples/designs: the sample designs of microtexture displace.</summary>
        internal static string Designs => Required("MT_DESIGNS");
        /// <summary>The CLI's library (cli.mtlib) of CliOutput (khaki twill, tags woven and cotton,
        /// sample T1 of 2026-03-01), a rendered sandpaper scan (sandpaper/, as P120 with notes) and an
        /// FDM one (fdm/, PLA print), added in that order; its list --json (list.json), show P120
        /// (P120.json, P120.png), search --like CliOutput --k 2 --json (search.json), search --like
        /// sandpaper --k 5 --colour-weight 0 --json (search-geometry.json) and export --csv
        /// (export.csv).</summary>
        internal static string Library => Required("MT_LIBRARY");
        /// <summary>A rendered glossy capture (capture/: sandpaper, Blinn–Phong highlight 0.3 at
        /// shininess 60, 160 × 120) and the CLI's reconstruction of it with --reflectance
        /// (texture/).</summary>
        internal static string Reflectance => Required("MT_REFLECTANCE");

        private static string Required(string variable)
        {
            string value = Environment.GetEnvironmentVariable(variable);
            if (string.IsNullOrEmpty(value))
            {
                Assert.Fail(variable + " is not set (run through dotnet-shim/test-mono.sh)");
            }
            return value;
        }

        /// <summary>A new folder path under the temporary folder (not created).</summary>
        internal static string ScratchPath() => Path.Combine(Path.GetTempPath(), "mt-nunit-" + Guid.NewGuid().ToString("N"));

        /// <summary>VmRSS of this process after a full collection (Linux).</summary>
        internal static long ResidentBytes()
        {
            GC.Collect();
            GC.WaitForPendingFinalizers();
            GC.Collect();
            string line = File.ReadAllLines("/proc/self/status").First(l => l.StartsWith("VmRSS:"));
            return long.Parse(line.Split(new[] { ' ', '\t' }, StringSplitOptions.RemoveEmptyEntries)[1]) * 1024;
        }
    }
}
