// The texture analysis over the C ABI (mt_analyze, mt_write_analysis): ISO 25178 parameters with
// their units in their names, as in analysis.json.
using System;
using System.Collections.Generic;
using System.Linq;

namespace MicroTexture.Native
{
    /// <summary>The F-operator (mt_form): what is removed before analysis.</summary>
    public enum SurfaceForm : uint
    {
        /// <summary>Nothing (parameters are still taken about the mean height).</summary>
        None = 0,
        /// <summary>The least-squares plane.</summary>
        Plane = 1,
        /// <summary>The least-squares polynomial of total degree FormDegree (1–10).</summary>
        Polynomial = 2,
    }

    /// <summary>How to analyse; the defaults are microtexture analyze's (plane, no S/L filter).</summary>
    public sealed class AnalysisOptions
    {
        public SurfaceForm Form { get; set; } = SurfaceForm.Plane;
        /// <summary>The polynomial's degree for SurfaceForm.Polynomial (1–10; the library checks).</summary>
        public int FormDegree { get; set; } = 1;
        /// <summary>S-filter nesting index λs, mm (ISO 16610-61 Gaussian low-pass); 0 for none.</summary>
        public double SFilterMm { get; set; }
        /// <summary>L-filter nesting index λc, mm (ISO 16610-61 Gaussian high-pass); 0 for none.</summary>
        public double LFilterMm { get; set; }
        /// <summary>Choose λs and λc from the ISO 25178-3 preferred series (both filters then 0).</summary>
        public bool IsoNesting { get; set; }

        internal NativeAnalysisOptions ToNative()
        {
            if (FormDegree < 0)
            {
                throw new ArgumentOutOfRangeException(nameof(FormDegree), FormDegree, "must not be negative");
            }
            var native = UnsafeNativeMethods.mt_analysis_options_default();
            native.Form = (uint)Form;
            native.FormDegree = (uint)FormDegree;
            native.SFilterMm = SFilterMm;
            native.LFilterMm = LFilterMm;
            native.IsoNesting = UnsafeNativeMethods.Flag(IsoNesting);
            return native;
        }
    }

    /// <summary>Every parameter of one analysis, by its analysis.json name (unit in the name);
    /// undefined ones (Sal_mm, Str, Spc_per_mm, psd_slope, hurst_exponent) are NaN.</summary>
    public sealed class AnalysisParameters
    {
        /// <summary>The names, in the order of Values: the ISO 25178 parameters, then the spectrum's
        /// summary.</summary>
        public static readonly IReadOnlyList<string> Names = new[]
        {
            "Sa_um", "Sq_um", "Ssk", "Sku", "Sp_um", "Sv_um", "Sz_um", "Sdq", "Sdr_percent",
            "Sal_mm", "Str", "Std_deg", "Sk_um", "Spk_um", "Svk_um", "Smr1_percent", "Smr2_percent",
            "Vmp_ml_m2", "Vmc_ml_m2", "Vvc_ml_m2", "Vvv_ml_m2", "Spd_per_mm2", "Spc_per_mm",
            "dominant_period_mm", "dominant_direction_deg", "lay_direction_deg", "psd_slope", "hurst_exponent",
        };

        internal AnalysisParameters(NativeAnalysis a)
        {
            SFilterMm = a.SFilterMm;
            LFilterMm = a.LFilterMm;
            Values = new[]
            {
                a.SaUm, a.SqUm, a.Ssk, a.Sku, a.SpUm, a.SvUm, a.SzUm, a.Sdq, a.SdrPercent,
                a.SalMm, a.Str, a.StdDeg, a.SkUm, a.SpkUm, a.SvkUm, a.Smr1Percent, a.Smr2Percent,
                a.VmpMlM2, a.VmcMlM2, a.VvcMlM2, a.VvvMlM2, a.SpdPerMm2, a.SpcPerMm,
                a.DominantPeriodMm, a.DominantDirectionDeg, a.LayDirectionDeg, a.PsdSlope, a.HurstExponent,
            };
        }

        /// <summary>The S-filter's nesting index as applied, mm; 0 for none.</summary>
        public double SFilterMm { get; }
        /// <summary>The L-filter's nesting index as applied, mm; 0 for none.</summary>
        public double LFilterMm { get; }
        /// <summary>The values, in the order of Names.</summary>
        public IReadOnlyList<double> Values { get; }

        /// <summary>The value of the parameter name (as in Names); an unknown name throws.</summary>
        public double this[string name]
        {
            get
            {
                int at = Names.ToList().IndexOf(name);
                if (at < 0)
                {
                    throw new ArgumentException("unknown parameter `" + name + "`; expected one of " + string.Join(", ", Names),
                        nameof(name));
                }
                return Values[at];
            }
        }
    }

    /// <summary>What WriteAnalysis writes besides analysis.json; the defaults are microtexture
    /// analyze's.</summary>
    public sealed class AnalysisExportOptions
    {
        /// <summary>The PNG plots and haptic.png (false: only analysis.json and haptic.json).</summary>
        public bool Plots { get; set; } = true;
        /// <summary>Sliding speed of the haptic card's contact, mm/s.</summary>
        public double SpeedMmS { get; set; } = 100.0;
        /// <summary>Sliding direction, degrees counter-clockwise from +x (y up).</summary>
        public double DirectionDeg { get; set; }
        public bool Replace { get; set; }

        internal NativeAnalysisExportOptions ToNative()
        {
            var native = UnsafeNativeMethods.mt_analysis_export_options_default();
            native.SpeedMmS = SpeedMmS;
            native.DirectionDeg = DirectionDeg;
            native.Plots = UnsafeNativeMethods.Flag(Plots);
            native.Replace = UnsafeNativeMethods.Flag(Replace);
            return native;
        }
    }
}
