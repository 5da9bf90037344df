// What every MicroTexture component shares: the tab, icons, unit conversion, option names and
// error reporting.
using System;
using System.Diagnostics.CodeAnalysis;
using System.Drawing;
using System.Linq;
using System.Threading;
using System.Threading.Tasks;
using Grasshopper.Kernel;
using MicroTexture.Native;
using Rhino;

namespace MicroTexture.Grasshopper
{
    internal static class Tab
    {
        internal const string Name = "MicroTexture";
        internal const string Scan = "Scan";
        internal const string Calibrate = "Calibrate";
        internal const string Remix = "Remix";
        internal const string Library = "Library";

        /// <summary>The description of every input that takes a scan or a remixed texture.</summary>
        internal const string TextureInputDescription =
            "A scan from Reconstruct, or a texture from Tile, Grow, Blend or Match";

        /// <summary>A 24×24 icon embedded as MicroTexture.Grasshopper.Icons.NAME.png.</summary>
        [SuppressMessage("Interoperability", "CA1416:Validate platform compatibility",
            Justification = "Grasshopper's icons are System.Drawing bitmaps; Rhino 8 supplies System.Drawing on Windows and macOS")]
        internal static Bitmap Icon(string name)
        {
            var stream = typeof(Tab).Assembly.GetManifestResourceStream("MicroTexture.Grasshopper.Icons." + name + ".png");
            return stream == null ? null : new Bitmap(stream);
        }

        /// <summary>Model units per millimetre of the active document (1 without one). UI thread only.</summary>
        internal static double ModelUnitsPerMm()
        {
            RhinoDoc doc = RhinoDoc.ActiveDoc;
            return doc == null ? 1.0 : RhinoMath.UnitScale(UnitSystem.Millimeters, doc.ModelUnitSystem);
        }

        /// <summary>The value of enum T that text names, as the command line spells it (case and
        /// hyphens ignored: frankot-chellappa, FrankotChellappa); otherwise an error listing them.</summary>
        internal static T Option<T>(string text, string input) where T : struct
        {
            string wanted = (text ?? "").Replace("-", "");
            foreach (T value in Enum.GetValues(typeof(T)).Cast<T>())
            {
                if (string.Equals(value.ToString(), wanted, StringComparison.OrdinalIgnoreCase))
                {
                    return value;
                }
            }
            string[] names = Enum.GetNames(typeof(T)).Select(Hyphenated).ToArray();
            throw new ArgumentException(input + ": unknown `" + text + "`; expected " + string.Join(", ", names));
        }

        /// <summary>What a Solver input says for the library's default solver.</summary>
        internal const string DefaultSolver = "default";

        /// <summary>The solver named by text: null (the library's default) for "default" or
        /// nothing, else one of the library's (Solvers.All), or an ArgumentException naming the
        /// input and listing them.</summary>
        internal static string Solver(string text, string input)
        {
            string wanted = (text ?? "").Trim();
            if (wanted.Length == 0 || wanted == DefaultSolver)
            {
                return null;
            }
            if (Solvers.All.Any(s => s.Name == wanted))
            {
                return wanted;
            }
            throw new ArgumentException(input + ": unknown `" + text + "`; expected " + DefaultSolver + ", "
                + string.Join(", ", Solvers.All.Select(s => s.Name)));
        }

        /// <summary>The value read by parse, its ArgumentException prefixed with the input's name.</summary>
        internal static T Named<T>(string input, Func<T> parse)
        {
            try
            {
                return parse();
            }
            catch (ArgumentException error)
            {
                throw new ArgumentException(input + ": " + error.Message);
            }
        }

        /// <summary>FrankotChellappa → frankot-chellappa.</summary>
        internal static string Hyphenated<T>(T value) where T : struct => Hyphenated(value.ToString());

        private static string Hyphenated(string name) =>
            string.Concat(name.Select((c, i) => i > 0 && char.IsUpper(c) && !char.IsUpper(name[i - 1])
                ? "-" + char.ToLowerInvariant(c)
                : char.ToLowerInvariant(c).ToString()));

        /// <summary>make's result, run on Rhino's UI thread for a worker (RhinoCommon's document and
        /// render objects belong to it), waiting for it or for cancel. Made after the wait was
        /// cancelled, it is discarded there.</summary>
        internal static T OnUiThread<T>(Func<T> make, Action<T> discard, CancellationToken cancel)
        {
            var made = new TaskCompletionSource<T>();
            using (cancel.Register(() => made.TrySetCanceled()))
            {
                // Posted from another task: InvokeOnUiThread may wait until the UI thread ran it.
                Task.Run(() => RhinoApp.InvokeOnUiThread(new Action(() =>
                {
                    if (made.Task.IsCompleted)
                    {
                        return;
                    }
                    try
                    {
                        T value = make();
                        if (!made.TrySetResult(value))
                        {
                            discard(value);
                        }
                    }
                    catch (Exception error)
                    {
                        made.TrySetException(error);
                    }
                })));
                try
                {
                    return made.Task.Result;
                }
                catch (AggregateException error)
                {
                    throw error.GetBaseException();
                }
            }
        }

        /// <summary>Shows a failure of one item on the component instead of letting it reach Rhino.</summary>
        internal static void Report(GH_Component component, int item, Exception error)
        {
            string text = error is MicroTextureException native
                ? native.Message + " (" + native.Status + ")"
                : error is ArgumentException || error is OperationCanceledException
                    ? error.Message
                    : error.GetType().Name + ": " + error.Message;
            component.AddRuntimeMessage(GH_RuntimeMessageLevel.Error, "item " + item + ": " + text);
        }
    }
}
