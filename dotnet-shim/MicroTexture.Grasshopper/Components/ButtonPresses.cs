using System.Collections.Generic;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>The presses of a button input, per item: a press is a turn to true, so each press
    /// is new work even with unchanged inputs, while a held toggle (or a recompute with the button
    /// up) is not.</summary>
    internal sealed class ButtonPresses
    {
        /// <summary>Per item: the button's last value and the presses so far.</summary>
        private readonly Dictionary<int, KeyValuePair<bool, int>> items = new Dictionary<int, KeyValuePair<bool, int>>();

        /// <summary>Records the button's value for this item; returns the presses so far, this one
        /// included if it just turned true.</summary>
        internal int Record(int item, bool down)
        {
            items.TryGetValue(item, out KeyValuePair<bool, int> last);
            int presses = down && !last.Key ? last.Value + 1 : last.Value;
            items[item] = new KeyValuePair<bool, int>(down, presses);
            return presses;
        }
    }
}
