// A material library over the C ABI (mt_library): a catalogue of scans in one SQLite file, shared
// with `microtexture library` — records added from texture folders, listed with their metadata,
// key ISO parameters and thumbnails, searched by similarity with the reasons of each match,
// removed, exported for spreadsheets.
using System;
using System.Collections.Generic;
using System.Linq;
using System.Runtime.InteropServices;

namespace MicroTexture.Native
{
    /// <summary>The file format of MaterialLibrary.Export (mt_library_format).</summary>
    public enum LibraryFormat : uint
    {
        Csv = 0,
        Json = 1,
    }

    /// <summary>What the caller says about a scan it adds.</summary>
    public sealed class LibraryEntry
    {
        /// <summary>The record's name, unique in its library; null: the folder's name.</summary>
        public string Name { get; set; }
        /// <summary>The material, e.g. "denim" (required).</summary>
        public string Material { get; set; }
        public IList<string> Tags { get; set; } = new List<string>();
        public string Notes { get; set; }
        /// <summary>The physical sample the scan is of (with Date); null: none.</summary>
        public string Sample { get; set; }
        /// <summary>The day of the scan, YYYY-MM-DD (with Sample).</summary>
        public string Date { get; set; }
    }

    /// <summary>One record of a library, copied out of the native handle.</summary>
    public sealed class LibraryRecord
    {
        public long Id { get; internal set; }
        public string Name { get; internal set; }
        public string Material { get; internal set; }
        /// <summary>Sorted.</summary>
        public IReadOnlyList<string> Tags { get; internal set; }
        public string Notes { get; internal set; }
        /// <summary>The physical sample; null for none.</summary>
        public string Sample { get; internal set; }
        /// <summary>The day of the scan (YYYY-MM-DD); null without a sample.</summary>
        public string Date { get; internal set; }
        /// <summary>When it was added, UTC, "YYYY-MM-DD HH:MM:SS".</summary>
        public string AddedUtc { get; internal set; }
        /// <summary>Its texture folder, absolute.</summary>
        public string Folder { get; internal set; }
        /// <summary>SHA-256 of its maps, hex.</summary>
        public string ContentHash { get; internal set; }
        public int Width { get; internal set; }
        public int Height { get; internal set; }
        public double PixelSizeMm { get; internal set; }
        /// <summary>Key parameters of its default analysis under their analysis.json names (Sa_um,
        /// Sq_um, Ssk, Sku, Sz_um, Sdq, Sal_mm, Str, dominant_period_mm, lay_direction_deg,
        /// psd_slope); NaN where undefined. Every parameter is in Json.</summary>
        public IReadOnlyDictionary<string, double> Parameters { get; internal set; }
        /// <summary>Its thumbnail: a PNG of at most 128 pixels on its longer side.</summary>
        public byte[] ThumbnailPng { get; internal set; }
        /// <summary>The record in full as JSON, what microtexture library show prints.</summary>
        public string Json { get; internal set; }

        /// <summary>The record's texture, read from its folder (meshes, maps, remixes).</summary>
        public Texture OpenTexture() => Texture.Open(Folder);

        public override string ToString() => Name + " (" + Material + ")";
    }

    /// <summary>A record near a query: distances (microtexture::library::search) and why.</summary>
    public sealed class LibraryMatch
    {
        public long Id { get; internal set; }
        public string Name { get; internal set; }
        public string Material { get; internal set; }
        /// <summary>√(geometry² + colour²).</summary>
        public double Distance { get; internal set; }
        public double GeometryDistance { get; internal set; }
        public double ColourDistance { get; internal set; }
        /// <summary>What agrees and differs most, in words with units.</summary>
        public IReadOnlyList<string> Reasons { get; internal set; }

        public override string ToString() => Name + " (" + Material + ") " + Distance.ToString("0.000");
    }

    /// <summary>The defaults are microtexture library search's: 5 matches, weights 1, 1, 1, colour 0.1.</summary>
    public sealed class SearchOptions
    {
        public int K { get; set; } = 5;
        public double ParameterWeight { get; set; } = 1.0;
        public double SpectrumWeight { get; set; } = 1.0;
        public double LayWeight { get; set; } = 1.0;
        /// <summary>0: geometry only.</summary>
        public double ColourWeight { get; set; } = 0.1;

        internal NativeSearchOptions ToNative()
        {
            if (K < 1)
            {
                throw new ArgumentOutOfRangeException(nameof(K), K, "expected 1 or more matches");
            }
            var native = UnsafeNativeMethods.mt_search_options_default();
            native.K = (UIntPtr)K;
            native.ParameterWeight = ParameterWeight;
            native.SpectrumWeight = SpectrumWeight;
            native.LayWeight = LayWeight;
            native.ColourWeight = ColourWeight;
            return native;
        }
    }

    /// <summary>An open library file. Calls on one are serialised by the library; another process
    /// (the CLI) may write the same file at once.</summary>
    public sealed class MaterialLibrary : IDisposable
    {
        private readonly LibraryHandle handle;

        private MaterialLibrary(LibraryHandle handle)
        {
            this.handle = handle;
        }

        /// <summary>A new, empty library file (never replacing one: Status.Library).</summary>
        public static MaterialLibrary Create(string path)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_create(Utf8.NulTerminated(path, nameof(path)),
                out LibraryHandle handle));
            return new MaterialLibrary(handle);
        }

        /// <summary>Opens a library file, checked and migrated: a foreign, truncated or damaged file
        /// is Status.Format, a missing one Status.Io, each naming it.</summary>
        public static MaterialLibrary Open(string path)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_open(Utf8.NulTerminated(path, nameof(path)),
                out LibraryHandle handle));
            return new MaterialLibrary(handle);
        }

        /// <summary>Opens the library file at path, or creates it when there is none.</summary>
        public static MaterialLibrary OpenOrCreate(string path) =>
            System.IO.File.Exists(path) ? Open(path) : Create(path);

        /// <summary>Reads and analyses a texture folder (a reconstruction's or a remix's) and adds it,
        /// as microtexture library add: the same scan twice is refused naming its record, unless its
        /// folder was moved, when the record is relinked. Returns the record's id; relinked says
        /// which happened.</summary>
        public long Add(string folder, LibraryEntry entry, out bool relinked)
        {
            if (entry == null)
            {
                throw new ArgumentNullException(nameof(entry));
            }
            if (entry.Material == null)
            {
                throw new ArgumentNullException(nameof(entry) + "." + nameof(entry.Material));
            }
            using (var strings = new NativeStrings())
            {
                IList<string> tags = entry.Tags ?? new string[0];
                var native = new NativeLibraryEntry
                {
                    Name = strings.Add(entry.Name),
                    Material = strings.Add(entry.Material),
                    Tags = strings.AddArray(tags),
                    TagCount = (UIntPtr)tags.Count,
                    Notes = strings.Add(entry.Notes),
                    Sample = strings.Add(entry.Sample),
                    Date = strings.Add(entry.Date),
                };
                MicroTextureException.Check(UnsafeNativeMethods.mt_library_add(handle,
                    Utf8.NulTerminated(folder, nameof(folder)), ref native, out NativeLibraryAdded added));
                relinked = added.Relinked != 0;
                return added.Id;
            }
        }

        public int Count
        {
            get
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_library_count(handle, out UIntPtr count));
                return (int)count;
            }
        }

        /// <summary>Every record, by name, with its thumbnail.</summary>
        public IReadOnlyList<LibraryRecord> Records()
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_list(handle, out LibraryRecordsHandle records));
            return Copy(records);
        }

        /// <summary>The record named name; an unknown name is Status.Library naming it.</summary>
        public LibraryRecord Find(string name)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_find(handle, Utf8.NulTerminated(name, nameof(name)),
                out LibraryRecordsHandle records));
            return Copy(records).Single();
        }

        /// <summary>Removes the record named name (its folder stays).</summary>
        public void Remove(string name)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_remove(handle, Utf8.NulTerminated(name, nameof(name))));
        }

        /// <summary>Every record's metadata and ISO parameters as CSV or JSON, as microtexture
        /// library export writes them; an existing file only with replace.</summary>
        public void Export(string path, LibraryFormat format, bool replace = false)
        {
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_export(handle, Utf8.NulTerminated(path, nameof(path)),
                (uint)format, UnsafeNativeMethods.Flag(replace)));
        }

        /// <summary>The records most like a texture folder (read and analysed now), nearest first;
        /// the folder's own record left out — microtexture library search --like.</summary>
        public IReadOnlyList<LibraryMatch> SearchLike(string folder, SearchOptions options = null)
        {
            var native = (options ?? new SearchOptions()).ToNative();
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_search_folder(handle,
                Utf8.NulTerminated(folder, nameof(folder)), ref native, out LibraryMatchesHandle matches));
            return Copy(matches);
        }

        /// <summary>The records most like a texture in hand (analysed now, as a folder is); one read
        /// from a record's folder leaves that record out.</summary>
        public IReadOnlyList<LibraryMatch> SearchLike(Texture texture, SearchOptions options = null)
        {
            if (texture == null)
            {
                throw new ArgumentNullException(nameof(texture));
            }
            var native = (options ?? new SearchOptions()).ToNative();
            MicroTextureException.Check(UnsafeNativeMethods.mt_library_search_texture(handle, texture.Handle,
                ref native, out LibraryMatchesHandle matches));
            return Copy(matches);
        }

        public void Dispose() => handle.Dispose();

        private static readonly string[] ParameterNames =
        {
            "Sa_um", "Sq_um", "Ssk", "Sku", "Sz_um", "Sdq", "Sal_mm", "Str", "dominant_period_mm", "lay_direction_deg",
            "psd_slope",
        };

        /// <summary>n NUL-terminated strings at the native array strings.</summary>
        private static string[] Strings(IntPtr strings, UIntPtr n) =>
            Enumerable.Range(0, (int)n)
                .Select(i => Utf8.FromNative(Marshal.ReadIntPtr(strings, i * IntPtr.Size)))
                .ToArray();

        private static IReadOnlyList<LibraryRecord> Copy(LibraryRecordsHandle records)
        {
            using (records)
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_library_records_count(records, out UIntPtr count));
                var copied = new List<LibraryRecord>();
                for (int i = 0; i < (int)count; ++i)
                {
                    MicroTextureException.Check(UnsafeNativeMethods.mt_library_records_get(records, (UIntPtr)i,
                        out NativeLibraryRecord r));
                    var png = new byte[(int)r.ThumbnailPngBytes];
                    MicroTextureException.Check(UnsafeNativeMethods.mt_library_records_copy_thumbnail_png(records,
                        (UIntPtr)i, png, (UIntPtr)png.Length));
                    double[] values =
                    {
                        r.SaUm, r.SqUm, r.Ssk, r.Sku, r.SzUm, r.Sdq, r.SalMm, r.Str, r.DominantPeriodMm,
                        r.LayDirectionDeg, r.PsdSlope,
                    };
                    copied.Add(new LibraryRecord
                    {
                        Id = r.Id,
                        Name = Utf8.FromNative(r.Name),
                        Material = Utf8.FromNative(r.Material),
                        Tags = Strings(r.Tags, r.TagCount),
                        Notes = Utf8.FromNative(r.Notes),
                        Sample = Utf8.FromNative(r.Sample),
                        Date = Utf8.FromNative(r.Date),
                        AddedUtc = Utf8.FromNative(r.AddedUtc),
                        Folder = Utf8.FromNative(r.Folder),
                        ContentHash = Utf8.FromNative(r.ContentHash),
                        Width = (int)r.Width,
                        Height = (int)r.Height,
                        PixelSizeMm = r.PixelSizeMm,
                        Parameters = ParameterNames.Zip(values, (name, value) => new KeyValuePair<string, double>(name, value))
                            .ToDictionary(p => p.Key, p => p.Value),
                        ThumbnailPng = png,
                        Json = Utf8.FromNative(r.Json),
                    });
                }
                return copied;
            }
        }

        private static IReadOnlyList<LibraryMatch> Copy(LibraryMatchesHandle matches)
        {
            using (matches)
            {
                MicroTextureException.Check(UnsafeNativeMethods.mt_library_matches_count(matches, out UIntPtr count));
                var copied = new List<LibraryMatch>();
                for (int i = 0; i < (int)count; ++i)
                {
                    MicroTextureException.Check(UnsafeNativeMethods.mt_library_matches_get(matches, (UIntPtr)i,
                        out NativeLibraryMatch m));
                    copied.Add(new LibraryMatch
                    {
                        Id = m.Id,
                        Name = Utf8.FromNative(m.Name),
                        Material = Utf8.FromNative(m.Material),
                        Distance = m.Distance,
                        GeometryDistance = m.GeometryDistance,
                        ColourDistance = m.ColourDistance,
                        Reasons = Strings(m.Reasons, m.ReasonCount),
                    });
                }
                return copied;
            }
        }
    }
}
