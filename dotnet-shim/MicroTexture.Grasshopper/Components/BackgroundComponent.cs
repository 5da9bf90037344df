using System;
using System.Collections.Generic;
using System.Linq;
using System.Threading;
using System.Threading.Tasks;
using Grasshopper.Kernel;
using Rhino;

namespace MicroTexture.Grasshopper.Components
{
    /// <summary>A component whose work runs on background tasks, so that a long scan or
    /// reconstruction never blocks Rhino: each solution reads one request per item, starts a task
    /// for each request it has no job for, and returns at once. A task that finishes expires the
    /// solution (on the UI thread); the next solution shows its result on its own item, a failure
    /// as that item's error. Jobs are kept by the key of their request, so a solution with
    /// unchanged inputs reuses them; a job no longer asked for is cancelled and its result
    /// disposed. After OpenNest's one-step-per-solution loop and SampleGhTaskCapable, but the
    /// solution does not wait for the tasks (GH_TaskCapableComponent would). Cancelled when the
    /// inputs change, by the CancelInput, or when the component or its document goes.</summary>
    public abstract class BackgroundComponent<TRequest, TResult> : GH_Component
        where TRequest : class
        where TResult : class
    {
        private sealed class Job
        {
            internal string Key;
            internal Task<TResult> Task;
            internal readonly CancellationTokenSource Cancel = new CancellationTokenSource();
            /// <summary>The last progress report ("reconstruct 40 %"), written by the task.</summary>
            internal volatile string Progress = "queued";
            /// <summary>Whether a solution has shown the finished task's outcome.</summary>
            internal bool Shown;
        }

        /// <summary>The jobs of the last solution, by item (null where an item had no request).</summary>
        private List<Job> jobs = new List<Job>();
        private List<Job> solving = new List<Job>();
        private int expiryPosted;

        protected BackgroundComponent(string name, string nickname, string description, string subCategory = Tab.Scan)
            : base(name, nickname, description, Tab.Name, subCategory)
        {
        }

        /// <summary>The request of this item, null for nothing to do; throws (or reports and
        /// returns null) when an input is wrong. Runs on the UI thread: read inputs only.</summary>
        protected abstract TRequest Read(IGH_DataAccess DA);

        /// <summary>Identifies a request: equal keys are the same work.</summary>
        protected abstract string Key(TRequest request);

        /// <summary>The work, on a background task; may throw. progress takes a short text.</summary>
        protected abstract TResult Work(TRequest request, Action<string> progress, CancellationToken cancel);

        /// <summary>Sets this item's outputs from its result (UI thread).</summary>
        protected abstract void Show(IGH_DataAccess DA, TResult result);

        /// <summary>Frees a result no item shows any more (by default nothing: Rhino geometry may
        /// still be previewed or baked).</summary>
        protected virtual void Release(TResult result) { }

        /// <summary>Whether an item without a request keeps its last result (Scan Sample between
        /// presses) instead of showing nothing.</summary>
        protected virtual bool HoldsLastResult => false;

        /// <summary>The index of a boolean input that cancels the running work while true (a
        /// button), or -1.</summary>
        protected virtual int CancelInput => -1;

        protected override void BeforeSolveInstance()
        {
            solving = new List<Job>();
            Message = null;
            Interlocked.Exchange(ref expiryPosted, 0);
        }

        protected sealed override void SolveInstance(IGH_DataAccess DA)
        {
            bool cancel = false;
            if (CancelInput >= 0 && DA.GetData(CancelInput, ref cancel) && cancel)
            {
                foreach (Job running in jobs.Where(j => j != null && !j.Task.IsCompleted))
                {
                    running.Cancel.Cancel();
                }
            }
            Job job = null;
            try
            {
                TRequest request = Read(DA);
                if (request != null)
                {
                    string key = Key(request);
                    job = solving.Concat(jobs).FirstOrDefault(j => j != null && j.Key == key) ?? Start(key, request);
                }
                else if (HoldsLastResult && DA.Iteration < jobs.Count)
                {
                    job = jobs[DA.Iteration];
                }
            }
            catch (Exception error)
            {
                Tab.Report(this, DA.Iteration, error);
            }
            solving.Add(job);
            if (job != null && job.Task.IsCompleted)
            {
                job.Shown = true;
                if (job.Task.Status == TaskStatus.RanToCompletion)
                {
                    Show(DA, job.Task.Result);
                    return;
                }
                Tab.Report(this, DA.Iteration, job.Task.Exception?.GetBaseException() ?? new OperationCanceledException());
            }
            // Pending or failed: this item's outputs are empty, so later items keep their places.
            for (int output = 0; output < Params.Output.Count; ++output)
            {
                DA.SetData(output, null);
            }
        }

        protected override void AfterSolveInstance()
        {
            foreach (Job dropped in jobs.Where(j => j != null).Except(solving))
            {
                Drop(dropped);
            }
            jobs = solving;
            Message = Status() ?? Message;
        }

        public override void RemovedFromDocument(GH_Document document)
        {
            DropAll();
            base.RemovedFromDocument(document);
        }

        public override void DocumentContextChanged(GH_Document document, GH_DocumentContext context)
        {
            if (context == GH_DocumentContext.Close)
            {
                DropAll();
            }
            base.DocumentContextChanged(document, context);
        }

        private void DropAll()
        {
            foreach (Job job in jobs.Where(j => j != null))
            {
                Drop(job);
            }
            jobs = new List<Job>();
        }

        private Job Start(string key, TRequest request)
        {
            var job = new Job { Key = key };
            CancellationToken cancel = job.Cancel.Token;
            job.Task = Task.Run(() =>
            {
                try
                {
                    return Work(request, text =>
                    {
                        job.Progress = text;
                        RhinoApp.InvokeOnUiThread(new Action(() =>
                        {
                            Message = Status() ?? Message;
                            OnDisplayExpired(false);
                        }));
                    }, cancel);
                }
                finally
                {
                    // The next solution shows the result; one expiry however many jobs finish.
                    if (Interlocked.Exchange(ref expiryPosted, 1) == 0)
                    {
                        RhinoApp.InvokeOnUiThread(new Action(ExpireIfUnshown));
                    }
                }
            }, cancel);
            return job;
        }

        /// <summary>Solves again when a job of the current items finished since it was last shown.</summary>
        private void ExpireIfUnshown()
        {
            if (OnPingDocument() != null && jobs.Any(j => j != null && j.Task.IsCompleted && !j.Shown))
            {
                ExpireSolution(true);
            }
        }

        /// <summary>Cancels a job and releases its result once the task is over.</summary>
        private void Drop(Job job)
        {
            job.Cancel.Cancel();
            job.Task.ContinueWith(task =>
            {
                if (task.Status == TaskStatus.RanToCompletion)
                {
                    Release(task.Result);
                }
                job.Cancel.Dispose();
            }, TaskScheduler.Default);
        }

        /// <summary>The component's message: what is still running, or nothing.</summary>
        private string Status()
        {
            List<Job> running = jobs.Concat(solving).Where(j => j != null && !j.Task.IsCompleted).Distinct().ToList();
            return running.Count == 0 ? null
                : running.Count == 1 ? running[0].Progress
                : running.Count + " running";
        }
    }
}
