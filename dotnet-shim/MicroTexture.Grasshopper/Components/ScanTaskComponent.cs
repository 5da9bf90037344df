using System;
using System.Threading.Tasks;
using Grasshopper.Kernel;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>A component whose work makes a scan on a task (GH_TaskCapableComponent): read a
    /// request from the inputs, do the work off the UI thread (cancellable through CancelToken),
    /// show the result; failures become runtime messages, never exceptions reaching Rhino.</summary>
    public abstract class ScanTaskComponent<TRequest> : GH_TaskCapableComponent<ScanTaskComponent<TRequest>.Result>
        where TRequest : class
    {
        public sealed class Result
        {
            public Scan Scan;
            /// <summary>The capture folder the work read or wrote.</summary>
            public string CaptureFolder;
            public Exception Error;
        }

        protected ScanTaskComponent(string name, string nickname, string description)
            : base(name, nickname, description, Tab.Name, Tab.Scan)
        {
        }

        /// <summary>The request from the inputs, or null (with a runtime message if wrong) to do nothing.</summary>
        protected abstract TRequest Read(IGH_DataAccess DA);

        /// <summary>The work; runs on a task and may throw.</summary>
        protected abstract Result Work(TRequest request);

        /// <summary>Sets the outputs from a successful result.</summary>
        protected abstract void Show(IGH_DataAccess DA, Result result);

        /// <summary>The result to show given this solution's (null when there was no request):
        /// by default exactly that.</summary>
        protected virtual Result Keep(Result result) => result;

        protected sealed override void SolveInstance(IGH_DataAccess DA)
        {
            if (InPreSolve)
            {
                TRequest request = Read(DA);
                if (request != null)
                {
                    TaskList.Add(Task.Run(() => Attempt(request), CancelToken));
                }
                return;
            }
            if (!GetSolveResults(DA, out Result result))
            {
                TRequest request = Read(DA);
                result = request == null ? null : Attempt(request);
            }
            result = Keep(result);
            if (result == null)
            {
                return;
            }
            if (result.Error != null)
            {
                Tab.Report(this, result.Error);
                return;
            }
            Show(DA, result);
        }

        private Result Attempt(TRequest request)
        {
            try
            {
                return Work(request);
            }
            catch (Exception error)
            {
                return new Result { Error = error };
            }
        }
    }
}
