using System;
using Grasshopper.Kernel;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>A component working on one scan from Reconstruct: the MicroTexture tab, the
    /// Scan input first, and failures shown as runtime messages.</summary>
    public abstract class ScanComponent : GH_Component
    {
        protected ScanComponent(string name, string nickname, string description)
            : base(name, nickname, description, Tab.Name, Tab.Scan)
        {
        }

        protected sealed override void RegisterInputParams(GH_InputParamManager pManager)
        {
            pManager.AddGenericParameter("Scan", "S", "A scan from Reconstruct", GH_ParamAccess.item);
            RegisterOptions(pManager);
        }

        /// <summary>Inputs after the scan (index 1 on).</summary>
        protected virtual void RegisterOptions(GH_InputParamManager pManager) { }

        protected sealed override void SolveInstance(IGH_DataAccess DA)
        {
            ScanGoo scan = null;
            if (!DA.GetData(0, ref scan) || !scan.IsValid)
            {
                return;
            }
            try
            {
                Solve(DA, scan.Value);
            }
            catch (Exception error)
            {
                Tab.Report(this, DA.Iteration, error);
            }
        }

        protected abstract void Solve(IGH_DataAccess DA, Scan scan);
    }
}
