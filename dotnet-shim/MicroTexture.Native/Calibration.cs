// The three calibrations of `microtexture calibrate` (mt_calibrate_lights / ring / flat): folders
// of images in, calibration.json and device profiles out, with the library's refusals — every
// output checked before any work and replaced only when asked, only the named files written, a
// profile rewritten only by CalibrateFlatInPlace.
using System;
using System.Collections.Generic;
using System.IO;
using System.Linq;

namespace MicroTexture.Native
{
    /// <summary>What a device profile states beyond its lights: the pixel size (mm, required), how
    /// its images relate to radiance (sRGB or linear) and the file name of its dark frame (null:
    /// none).</summary>
    public sealed class DeviceDescription
    {
        public double PixelSizeMm { get; set; }
        public CaptureEncoding Encoding { get; set; } = CaptureEncoding.Srgb;
        public string Dark { get; set; }

        internal NativeDeviceDescription ToNative(NativeStrings strings)
        {
            var native = UnsafeNativeMethods.mt_device_description_default();
            native.PixelSizeMm = PixelSizeMm;
            native.Encoding = (uint)Encoding;
            native.Dark = strings.Add(Dark);
            return native;
        }
    }

    public static class Calibration
    {
        /// <summary>The name of a calibration's details where none is given (the library's default).</summary>
        public const string CalibrationFile = "calibration.json";
        /// <summary>The flat field's polynomial degree of the command line (MT_FLAT_FIELD_DEFAULT_DEGREE).</summary>
        public const int DefaultFlatFieldDegree = 5;

        /// <summary>Distant lights from the chrome-ball images of sphereFolder (the images its
        /// capture.json names, or every image but masks and dark frames in natural order), written
        /// to calibrationFile (null: calibration.json in sphereFolder) and, when profile is given,
        /// a device profile of those lights described by device. mask (may be null) is a 0/255
        /// silhouette of the ball. Returns the calibration file written.</summary>
        public static string CalibrateLights(string sphereFolder, string calibrationFile = null, string mask = null,
            string profile = null, DeviceDescription device = null, bool replace = false)
        {
            if (sphereFolder == null)
            {
                throw new ArgumentNullException(nameof(sphereFolder));
            }
            if (profile != null && device == null)
            {
                throw new ArgumentNullException(nameof(device), "a device profile needs the device's description");
            }
            string written = calibrationFile ?? Path.Combine(sphereFolder, CalibrationFile);
            using (var strings = new NativeStrings())
            {
                var native = (device ?? new DeviceDescription()).ToNative(strings);
                MicroTextureException.Check(UnsafeNativeMethods.mt_calibrate_lights(
                    Utf8.NulTerminated(sphereFolder, nameof(sphereFolder)), Utf8.NulTerminatedOrNull(mask),
                    Utf8.NulTerminated(written, nameof(calibrationFile)), Utf8.NulTerminatedOrNull(profile), ref native,
                    UnsafeNativeMethods.Flag(replace)));
            }
            return written;
        }

        /// <summary>Near-field LED positions from chrome balls of ballDiameterMm resting on the sample
        /// plane at two or more places (one folder each, the same image names in each), written as
        /// the device profile profile (described by device) with the details in calibrationFile
        /// (null: calibration.json beside the profile). Returns the calibration file written.</summary>
        public static string CalibrateRing(IList<string> sphereFolders, double ballDiameterMm, string profile,
            DeviceDescription device, string calibrationFile = null, bool replace = false)
        {
            if (sphereFolders == null)
            {
                throw new ArgumentNullException(nameof(sphereFolders));
            }
            if (device == null)
            {
                throw new ArgumentNullException(nameof(device));
            }
            byte[] profilePath = Utf8.NulTerminated(profile, nameof(profile));
            string written = calibrationFile
                ?? Path.Combine(Path.GetDirectoryName(Path.GetFullPath(profile)), CalibrationFile);
            using (var strings = new NativeStrings())
            {
                IntPtr[] folders = sphereFolders.Select(folder => strings.Add(folder ?? throw new ArgumentNullException(
                    nameof(sphereFolders), "a chrome-ball folder is null"))).ToArray();
                var native = device.ToNative(strings);
                MicroTextureException.Check(UnsafeNativeMethods.mt_calibrate_ring(folders, (UIntPtr)folders.Length,
                    ballDiameterMm, profilePath, ref native, Utf8.NulTerminated(written, nameof(calibrationFile)),
                    UnsafeNativeMethods.Flag(replace)));
            }
            return written;
        }

        /// <summary>The flat field of the white-card images in whiteFolder (named as in the device
        /// profile profile, taken with its device) into a new profile file outProfile.</summary>
        public static void CalibrateFlat(string whiteFolder, string profile, string outProfile,
            int degree = DefaultFlatFieldDegree, bool replace = false)
        {
            Flat(whiteFolder, profile, degree, Utf8.NulTerminated(outProfile, nameof(outProfile)), false, replace);
        }

        /// <summary>The flat field of the white-card images in whiteFolder, written into the device
        /// profile profile itself (the only call that rewrites a profile).</summary>
        public static void CalibrateFlatInPlace(string whiteFolder, string profile, int degree = DefaultFlatFieldDegree)
        {
            Flat(whiteFolder, profile, degree, null, true, false);
        }

        private static void Flat(string whiteFolder, string profile, int degree, byte[] outProfile, bool inPlace,
            bool replace)
        {
            if (degree < 0)
            {
                throw new ArgumentOutOfRangeException(nameof(degree), degree, "the flat-field degree must not be negative");
            }
            MicroTextureException.Check(UnsafeNativeMethods.mt_calibrate_flat(
                Utf8.NulTerminated(whiteFolder, nameof(whiteFolder)), Utf8.NulTerminated(profile, nameof(profile)),
                (uint)degree, outProfile, UnsafeNativeMethods.Flag(inPlace), UnsafeNativeMethods.Flag(replace)));
        }
    }
}
