// The material library through the wrapper against the CLI's: test-mono.sh builds a library of the
// CLI's reconstruction and two rendered scans with `microtexture library`, and records what it
// lists, shows, searches and exports; the wrapper builds its own library of the same folders with
// the same entries and must find the same records, thumbnails, matches (distances to the last
// bits, reasons word for word) and table. Misuse and damaged files are named.
using System;
using System.Collections.Generic;
using System.Globalization;
using System.IO;
using System.Linq;
using System.Text.RegularExpressions;
using NUnit.Framework;

namespace MicroTexture.Native.Tests
{
    [TestFixture]
    public class LibraryTests
    {
        private string folder;
        private MaterialLibrary library;

        private static string Sandpaper => Path.Combine(TestData.Library, "sandpaper");
        private static string Fdm => Path.Combine(TestData.Library, "fdm");

        [SetUp]
        public void AddTheClisScans()
        {
            folder = TestData.ScratchPath();
            Directory.CreateDirectory(folder);
            library = MaterialLibrary.Create(Path.Combine(folder, "swatches.mtlib"));
            bool relinked;
            library.Add(TestData.CliOutput, new LibraryEntry
            {
                Material = "khaki twill",
                Tags = new[] { "woven", "cotton" },
                Sample = "T1",
                Date = "2026-03-01",
            }, out relinked);
            Assert.IsFalse(relinked);
            library.Add(Sandpaper, new LibraryEntry { Name = "P120", Material = "sandpaper", Notes = "aluminium oxide" }, out relinked);
            library.Add(Fdm, new LibraryEntry { Material = "PLA print" }, out relinked);
        }

        [TearDown]
        public void RemoveTheLibrary()
        {
            library.Dispose();
            Directory.Delete(folder, true);
        }

        /// <summary>The JSON objects of a list the CLI printed (no nested objects).</summary>
        private static List<string> Objects(string json) =>
            Regex.Matches(json, @"\{[^{}]*\}").Cast<Match>().Select(m => m.Value).ToList();

        private static string Text(string json, string key)
        {
            Match match = Regex.Match(json, "\"" + key + "\": (null|\"((?:[^\"\\\\]|\\\\.)*)\")");
            Assert.IsTrue(match.Success, key + " in " + json);
            return match.Groups[1].Value == "null" ? null : Regex.Unescape(match.Groups[2].Value);
        }

        private static double Number(string json, string key)
        {
            Match match = Regex.Match(json, "\"" + key + "\": (null|[-+0-9.eE]+)");
            Assert.IsTrue(match.Success, key + " in " + json);
            return match.Groups[1].Value == "null" ? double.NaN : double.Parse(match.Groups[1].Value, CultureInfo.InvariantCulture);
        }

        private static List<string> Texts(string json, string key)
        {
            Match list = Regex.Match(json, "\"" + key + "\": \\[(.*?)\\]", RegexOptions.Singleline);
            Assert.IsTrue(list.Success, key + " in " + json);
            return Regex.Matches(list.Groups[1].Value, "\"((?:[^\"\\\\]|\\\\.)*)\"").Cast<Match>()
                .Select(m => Regex.Unescape(m.Groups[1].Value)).ToList();
        }

        /// <summary>JSON's shortest round-trip text, parsed by Mono: equal to the last bits.</summary>
        private static void AssertClose(double expected, double actual, string what)
        {
            if (double.IsNaN(expected))
            {
                Assert.IsNaN(actual, what);
            }
            else
            {
                Assert.AreEqual(expected, actual, 1e-12 * Math.Abs(expected), what);
            }
        }

        [Test]
        public void RecordsAreTheOnesTheCliListsAndShows()
        {
            Assert.AreEqual(3, library.Count);
            IReadOnlyList<LibraryRecord> records = library.Records();
            List<string> listed = Objects(File.ReadAllText(Path.Combine(TestData.Library, "list.json")));
            Assert.AreEqual(listed.Count, records.Count);
            for (int i = 0; i < records.Count; ++i)
            {
                LibraryRecord record = records[i];
                Assert.AreEqual(Text(listed[i], "name"), record.Name);
                Assert.AreEqual(Text(listed[i], "material"), record.Material);
                CollectionAssert.AreEqual(Texts(listed[i], "tags"), record.Tags);
                Assert.AreEqual(Text(listed[i], "sample"), record.Sample);
                Assert.AreEqual(Text(listed[i], "date"), record.Date);
                Assert.AreEqual(Text(listed[i], "folder"), record.Folder);
            }
            LibraryRecord twill = records.Single(r => r.Material == "khaki twill");
            CollectionAssert.AreEqual(new[] { "cotton", "woven" }, twill.Tags);
            Assert.AreEqual(Path.GetFileName(TestData.CliOutput), twill.Name);
            Assert.AreEqual(640, twill.Width);
            Assert.AreEqual(0.015, twill.PixelSizeMm, 1e-12);
            // The twill's yarn pitch is 0.5 mm.
            Assert.AreEqual(0.5, twill.Parameters["dominant_period_mm"], 0.015);

            LibraryRecord p120 = library.Find("P120");
            string shown = File.ReadAllText(Path.Combine(TestData.Library, "P120.json"));
            Assert.AreEqual("aluminium oxide", p120.Notes);
            Assert.IsNull(p120.Sample);
            Assert.AreEqual(Text(shown, "content_hash"), p120.ContentHash);
            foreach (KeyValuePair<string, double> parameter in p120.Parameters)
            {
                AssertClose(Number(shown, parameter.Key), parameter.Value, parameter.Key);
            }
            StringAssert.Contains("\"Spd_per_mm2\":", p120.Json);
            CollectionAssert.AreEqual(File.ReadAllBytes(Path.Combine(TestData.Library, "P120.png")), p120.ThumbnailPng);
        }

        private static void AssertMatches(string cliJson, IReadOnlyList<LibraryMatch> matches)
        {
            List<string> expected = Objects(File.ReadAllText(Path.Combine(TestData.Library, cliJson)));
            Assert.AreEqual(expected.Count, matches.Count, cliJson);
            for (int i = 0; i < matches.Count; ++i)
            {
                Assert.AreEqual(Text(expected[i], "name"), matches[i].Name, cliJson);
                Assert.AreEqual(Text(expected[i], "material"), matches[i].Material, cliJson);
                AssertClose(Number(expected[i], "distance"), matches[i].Distance, cliJson + " distance");
                AssertClose(Number(expected[i], "geometry_distance"), matches[i].GeometryDistance, cliJson + " geometry");
                AssertClose(Number(expected[i], "colour_distance"), matches[i].ColourDistance, cliJson + " colour");
                CollectionAssert.AreEqual(Texts(expected[i], "reasons"), matches[i].Reasons, cliJson + " reasons");
            }
        }

        [Test]
        public void SearchesFindWhatTheCliFindsWithTheSameReasons()
        {
            IReadOnlyList<LibraryMatch> likeTwill = library.SearchLike(TestData.CliOutput, new SearchOptions { K = 2 });
            Assert.AreEqual(2, likeTwill.Count);
            Assert.IsFalse(likeTwill.Any(m => m.Material == "khaki twill"), "the folder's own record is left out");
            AssertMatches("search.json", likeTwill);
            // Like the record's texture in hand: the same matches.
            LibraryRecord twill = library.Records().Single(r => r.Material == "khaki twill");
            using (Texture texture = twill.OpenTexture())
            {
                AssertMatches("search.json", library.SearchLike(texture, new SearchOptions { K = 2 }));
            }
            IReadOnlyList<LibraryMatch> geometry = library.SearchLike(Sandpaper, new SearchOptions { ColourWeight = 0 });
            Assert.IsTrue(geometry.All(m => m.ColourDistance == 0.0));
            AssertMatches("search-geometry.json", geometry);
        }

        [Test]
        public void TheExportIsTheClisButForTheTimeOfAdding()
        {
            string path = Path.Combine(folder, "records.csv");
            library.Export(path, LibraryFormat.Csv);
            Func<string, string[]> withoutAdded = file => File.ReadAllLines(file)
                .Select(line => string.Join(",", line.Split(',').Where((cell, i) => i != 5))).ToArray();
            StringAssert.StartsWith("name,material,tags,sample,date,added_utc,", File.ReadAllText(path));
            CollectionAssert.AreEqual(withoutAdded(Path.Combine(TestData.Library, "export.csv")), withoutAdded(path));
            var error = Assert.Throws<MicroTextureException>(() => library.Export(path, LibraryFormat.Csv));
            Assert.AreEqual(Status.OutputExists, error.Status);
            library.Export(path, LibraryFormat.Json, replace: true);
            StringAssert.Contains("\"format\": \"microtexture-library-export/1\"", File.ReadAllText(path));
        }

        [Test]
        public void RemovingForgetsTheRecordButNotItsFolder()
        {
            library.Remove("P120");
            Assert.AreEqual(2, library.Count);
            Assert.IsTrue(File.Exists(Path.Combine(Sandpaper, "height.tiff")));
            var error = Assert.Throws<MicroTextureException>(() => library.Find("P120"));
            Assert.AreEqual(Status.Library, error.Status);
            StringAssert.Contains("no record named `P120`", error.Message);
        }

        [Test]
        public void MisuseAndDamagedFilesAreNamed()
        {
            bool relinked;
            var error = Assert.Throws<MicroTextureException>(() =>
                library.Add(Sandpaper, new LibraryEntry { Name = "again", Material = "sandpaper" }, out relinked));
            Assert.AreEqual(Status.Library, error.Status);
            StringAssert.Contains("as record `P120`", error.Message);
            error = Assert.Throws<MicroTextureException>(() =>
                library.Add(Fdm, new LibraryEntry { Material = "PLA", Sample = "S1", Date = "2026-02-30" }, out relinked));
            Assert.AreEqual(Status.Parameter, error.Status);
            StringAssert.Contains("`entry.date`: `2026-02-30`", error.Message);
            error = Assert.Throws<MicroTextureException>(() =>
                library.Add(Fdm, new LibraryEntry { Material = "PLA", Tags = new[] { "" } }, out relinked));
            StringAssert.Contains("`entry.tags`", error.Message);
            Assert.Throws<ArgumentNullException>(() => library.Add(Fdm, new LibraryEntry(), out relinked));
            error = Assert.Throws<MicroTextureException>(() =>
                library.SearchLike(TestData.CliOutput, new SearchOptions { ColourWeight = -1 }));
            Assert.AreEqual(Status.Parameter, error.Status);
            StringAssert.Contains("`options.colour_weight`", error.Message);
            Assert.Throws<ArgumentOutOfRangeException>(() => library.SearchLike(TestData.CliOutput, new SearchOptions { K = 0 }));

            string path = Path.Combine(folder, "swatches.mtlib");
            error = Assert.Throws<MicroTextureException>(() => MaterialLibrary.Create(path));
            Assert.AreEqual(Status.Library, error.Status);
            StringAssert.Contains("exists already", error.Message);
            byte[] file = File.ReadAllBytes(Path.Combine(TestData.Library, "cli.mtlib"));
            string cut = Path.Combine(folder, "cut.mtlib");
            File.WriteAllBytes(cut, file.Take(file.Length / 2).ToArray());
            error = Assert.Throws<MicroTextureException>(() => MaterialLibrary.Open(cut));
            Assert.AreEqual(Status.Format, error.Status);
            StringAssert.Contains("cut.mtlib", error.Message);
            StringAssert.Contains("truncated", error.Message);
            error = Assert.Throws<MicroTextureException>(() => MaterialLibrary.Open(Path.Combine(folder, "none.mtlib")));
            Assert.AreEqual(Status.Io, error.Status);
        }
    }
}
